"""The pure state table: every transition of docs/architecture.md, nothing else."""

from __future__ import annotations

import pytest

from drone_agent.mission import machine
from drone_agent.mission.machine import AIRBORNE, TERMINAL, IllegalTransition, Trigger
from skydrop_contracts.enums import AgentState as S


def test_nominal_delivery_path() -> None:
    path = [
        (Trigger.ASSIGNED, S.READY),
        (Trigger.START, S.TAKEOFF),
        (Trigger.AIRBORNE, S.ENROUTE),
        (Trigger.ARRIVED, S.APPROACH),
        (Trigger.MARKER_FOUND, S.PRECISION_LANDING),
        (Trigger.TOUCHDOWN, S.LANDED),
        (Trigger.DROP_GO, S.RELEASING),
        (Trigger.RELEASED, S.RETURN_TAKEOFF),
        (Trigger.AIRBORNE, S.RETURNING),
        (Trigger.ARRIVED, S.HOME_LANDING),
        (Trigger.TOUCHDOWN, S.COMPLETED),
    ]
    state = S.IDLE
    for trigger, expected in path:
        state = machine.next_state(state, trigger)
        assert state is expected


def test_marker_not_found_and_fallback_land_by_position() -> None:
    assert machine.next_state(S.APPROACH, Trigger.MARKER_NOT_FOUND) is S.POSITION_LANDING
    assert machine.next_state(S.PRECISION_LANDING, Trigger.FALLBACK) is S.POSITION_LANDING


def test_no_go_takes_the_parcel_home() -> None:
    assert machine.next_state(S.LANDED, Trigger.DROP_NO_GO) is S.RETURN_TAKEOFF
    assert machine.next_state(S.RELEASING, Trigger.RELEASE_FAILED) is S.RETURN_TAKEOFF


@pytest.mark.parametrize("state", sorted(AIRBORNE))
def test_every_airborne_state_takes_the_emergency_commands(state: S) -> None:
    assert machine.next_state(state, Trigger.HOLD) is S.HOLD
    assert machine.next_state(state, Trigger.EXTERNAL) is S.HOLD
    assert machine.next_state(state, Trigger.ABORT) is S.ABORTED
    assert machine.next_state(state, Trigger.FAULT) is S.FAILED
    assert machine.resume_target(S.HOLD, state) is state
    if state is not S.EMERGENCY_LANDING:
        assert machine.next_state(state, Trigger.LAND) is S.EMERGENCY_LANDING


@pytest.mark.parametrize("state", [S.IDLE, S.READY, S.LANDED, S.RELEASING, *sorted(TERMINAL)])
def test_ground_states_refuse_hold(state: S) -> None:
    with pytest.raises(IllegalTransition):
        machine.next_state(state, Trigger.HOLD)


def test_hold_leads_to_land_return_or_abort_and_resume_needs_a_held_flight() -> None:
    assert machine.next_state(S.HOLD, Trigger.LAND) is S.EMERGENCY_LANDING
    assert machine.next_state(S.HOLD, Trigger.RETURN_HOME) is S.RETURN_HOME
    assert machine.next_state(S.HOLD, Trigger.ABORT) is S.ABORTED
    with pytest.raises(IllegalTransition):
        machine.resume_target(S.HOLD, S.IDLE)
    with pytest.raises(IllegalTransition):
        machine.resume_target(S.ENROUTE, S.ENROUTE)


@pytest.mark.parametrize("state", sorted(TERMINAL))
def test_terminal_states_accept_a_new_delivery_and_nothing_else(state: S) -> None:
    assert machine.next_state(state, Trigger.ASSIGNED) is S.READY
    for trigger in set(Trigger) - {Trigger.ASSIGNED, Trigger.ASSIGN_FAILED}:
        assert not machine.allowed(state, trigger)


def test_start_only_from_ready() -> None:
    starters = [s for s in S if machine.allowed(s, Trigger.START)]
    assert starters == [S.READY]
