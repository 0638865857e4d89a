"""The delivery state machine of docs/architecture.md as a pure table.

``next_state(state, trigger)`` is the whole machine: no I/O, no clock. The
controller feeds it triggers (from phases, commands and the autopilot) and
turns every change into an event. ``HOLD`` remembers where it came from;
``resume`` returns there (``resume_target``).

Terminal states (``COMPLETED``, ``ABORTED``, ``FAILED``) accept a new
delivery (the controller is back in ``IDLE`` before its first event). ``abort`` in the air hands the vehicle to the autopilot's return
to launch and ends the delivery at once; ``land`` lands where it is and ends
it ``ABORTED`` on touchdown.
"""

from __future__ import annotations

from enum import StrEnum

from skydrop_contracts.enums import AIRBORNE_STATES, TERMINAL_STATES, CommandAction
from skydrop_contracts.enums import AgentState as S


class Trigger(StrEnum):
    ASSIGNED = "assigned"  # mission uploaded and pre-flight checks passed
    ASSIGN_FAILED = "assign_failed"  # upload or pre-flight checks failed
    START = "start"
    AIRBORNE = "airborne"  # take-off altitude reached
    ARRIVED = "arrived"  # over the last point (approach point)
    MARKER_FOUND = "marker_found"
    MARKER_NOT_FOUND = "marker_not_found"
    FALLBACK = "fallback"  # vision landing gave up: land on the point
    TOUCHDOWN = "touchdown"
    DROP_GO = "drop_go"
    DROP_NO_GO = "drop_no_go"
    RELEASED = "released"
    RELEASE_FAILED = "release_failed"
    HOLD = "hold"  # operator hold
    RESUME = "resume"  # back to the held state: see resume_target
    EXTERNAL = "external"  # someone else changed the flight mode: yield
    RESTARTED_AIRBORNE = "restarted_airborne"  # the agent started and found the vehicle flying
    LAND = "land"
    RETURN_HOME = "return_home"
    ABORT = "abort"
    FAULT = "fault"


# The terminal and the airborne states, as the GCS and the UI know them too.
TERMINAL = TERMINAL_STATES
AIRBORNE = AIRBORNE_STATES
#: Airborne states before the parcel drop (the link-loss policy applies to them).
OUTBOUND = frozenset({S.TAKEOFF, S.ENROUTE, S.APPROACH, S.PRECISION_LANDING, S.POSITION_LANDING})

_T = Trigger
_TABLE: dict[tuple[S, Trigger], S] = {
    (S.TAKEOFF, _T.AIRBORNE): S.ENROUTE,
    (S.ENROUTE, _T.ARRIVED): S.APPROACH,
    (S.APPROACH, _T.MARKER_FOUND): S.PRECISION_LANDING,
    (S.APPROACH, _T.MARKER_NOT_FOUND): S.POSITION_LANDING,
    (S.PRECISION_LANDING, _T.FALLBACK): S.POSITION_LANDING,
    (S.PRECISION_LANDING, _T.TOUCHDOWN): S.LANDED,
    (S.POSITION_LANDING, _T.TOUCHDOWN): S.LANDED,
    (S.LANDED, _T.DROP_GO): S.RELEASING,
    (S.LANDED, _T.DROP_NO_GO): S.RETURN_TAKEOFF,
    (S.LANDED, _T.RETURN_HOME): S.RETURN_TAKEOFF,
    (S.RELEASING, _T.RELEASED): S.RETURN_TAKEOFF,
    (S.RELEASING, _T.RELEASE_FAILED): S.RETURN_TAKEOFF,
    (S.RETURN_TAKEOFF, _T.AIRBORNE): S.RETURNING,
    (S.RETURNING, _T.ARRIVED): S.HOME_LANDING,
    (S.HOME_LANDING, _T.TOUCHDOWN): S.COMPLETED,
    (S.RETURN_HOME, _T.TOUCHDOWN): S.COMPLETED,
    (S.EMERGENCY_LANDING, _T.TOUCHDOWN): S.ABORTED,
    (S.READY, _T.START): S.TAKEOFF,
    (S.READY, _T.ABORT): S.ABORTED,
    (S.LANDED, _T.ABORT): S.ABORTED,
    (S.RELEASING, _T.ABORT): S.ABORTED,
    (S.HOLD, _T.LAND): S.EMERGENCY_LANDING,
    (S.HOLD, _T.RETURN_HOME): S.RETURN_HOME,
    (S.HOLD, _T.ABORT): S.ABORTED,
    (S.HOLD, _T.TOUCHDOWN): S.ABORTED,  # someone else landed it while the agent yielded
    (S.IDLE, _T.RESTARTED_AIRBORNE): S.HOLD,
}
for _s in (S.IDLE, S.READY, *TERMINAL):
    _TABLE[(_s, _T.ASSIGNED)] = S.READY
    _TABLE[(_s, _T.ASSIGN_FAILED)] = S.FAILED
for _s in AIRBORNE:
    _TABLE[(_s, _T.HOLD)] = S.HOLD
    _TABLE[(_s, _T.EXTERNAL)] = S.HOLD
    _TABLE[(_s, _T.RESTARTED_AIRBORNE)] = S.HOLD
    _TABLE[(_s, _T.ABORT)] = S.ABORTED
    if _s is not S.EMERGENCY_LANDING:
        _TABLE[(_s, _T.LAND)] = S.EMERGENCY_LANDING
    if _s not in (S.RETURN_HOME, S.EMERGENCY_LANDING):
        _TABLE[(_s, _T.RETURN_HOME)] = S.RETURN_HOME
for _s in set(S) - TERMINAL - {S.IDLE}:
    _TABLE[(_s, _T.FAULT)] = S.FAILED

#: The trigger each GCS command fires (``resume`` is handled by ``resume_target``).
COMMAND_TRIGGERS: dict[CommandAction, Trigger] = {
    CommandAction.START: Trigger.START,
    CommandAction.HOLD: Trigger.HOLD,
    CommandAction.LAND: Trigger.LAND,
    CommandAction.RETURN_HOME: Trigger.RETURN_HOME,
    CommandAction.ABORT: Trigger.ABORT,
}


class IllegalTransition(ValueError):
    pass


def next_state(state: S, trigger: Trigger) -> S:
    """The state after ``trigger`` in ``state``; raises ``IllegalTransition`` if the table has none."""
    try:
        return _TABLE[(state, trigger)]
    except KeyError:
        raise IllegalTransition(f"{trigger} is not possible in {state}") from None


def allowed(state: S, trigger: Trigger) -> bool:
    return (state, trigger) in _TABLE


def resume_target(state: S, held_from: S | None) -> S:
    """Where ``resume`` goes from ``state``: back to the airborne state that was held."""
    if state is not S.HOLD:
        raise IllegalTransition(f"resume is only possible in hold, not in {state}")
    if held_from is None or held_from not in AIRBORNE:
        raise IllegalTransition("nothing to resume: no delivery was being flown before the hold")
    return held_from
