"""The delivery state machine flying a kinematic vehicle: nominal delivery, commands, policies."""

from __future__ import annotations

import asyncio

import pytest

from drone_agent.mission.phases.flight import PassedItemWatch
from drone_agent.mission.phases.landing import PositionLandingPhase
from drone_agent.vehicle.base import FlightMode
from skydrop_contracts.enums import AgentState as S
from skydrop_contracts.enums import CommandAction as A
from skydrop_contracts.enums import EventKind as K
from skydrop_contracts.geo import LocalProjection, Ned, distance_m

from ..conftest import DESTINATION, HOME, Flight, assignment, fast_settings

NOMINAL = [
    "ready",
    "takeoff",
    "enroute",
    "approach",
    "position_landing",
    "landed",
    "releasing",
    "return_takeoff",
    "returning",
    "home_landing",
    "completed",
]


async def fly_to(flight: Flight, state: S) -> None:
    await flight.assign()
    await flight.wait_state(S.READY)
    assert (await flight.command(A.START)).ok
    await flight.wait_state(state)


async def test_full_delivery_goes_through_every_state_and_releases_on_the_roof(
    flight: Flight,
) -> None:
    await fly_to(flight, S.COMPLETED)
    assert await flight.states() == NOMINAL
    kinds = await flight.kinds()
    assert (
        kinds.index(K.PREFLIGHT) < kinds.index(K.MISSION_UPLOADED) < kinds.index(K.PARCEL_RELEASED)
    )
    assert (
        kinds.index(K.DROP_DECISION)
        < kinds.index(K.PARCEL_RELEASED)
        < kinds.index(K.DELIVERY_CONFIRMED)
    )
    # three items of M and three of R reached, in order
    reached = await flight.bodies(K.WAYPOINT_REACHED)
    assert [b["index"] for b in reached] == [0, 1, 2, 0, 1, 2]
    assert flight.vehicle.gripper_released
    assert flight.snapshots == ["delivery_confirmation"]
    confirmed = (await flight.bodies(K.DELIVERY_CONFIRMED))[0]
    assert confirmed["gripper_ack"] is True and confirmed["snapshot_id"] == "snap-1"
    landed = await flight.bodies(K.LANDED)
    assert len(landed) == 2 and landed[0]["target_error_m"] < 0.5
    final = [e for e in await flight.events() if e.kind is K.STATE_CHANGED][-1]
    assert final.body["parcel_released"] is True and final.delivery_id == 7
    st = flight.vehicle.state()
    assert distance_m(st.position, HOME) < 0.5 and not st.in_air and not st.armed  # type: ignore[arg-type]
    seqs = [e.seq for e in await flight.events()]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)


async def test_outbound_mission_is_uploaded_amsl_and_return_mission_on_the_roof(
    flight: Flight,
) -> None:
    await fly_to(flight, S.RETURNING)
    items = flight.vehicle.items
    assert [round(i.point.alt_amsl, 3) for i in items] == [
        round(DESTINATION.alt_amsl + 10, 3),
        102.0,
        HOME.alt_amsl + 10,
    ]
    assert flight.vehicle.calls.count("upload_mission") == 2


async def test_hold_stops_and_resume_continues_the_route(flight: Flight) -> None:
    await fly_to(flight, S.ENROUTE)
    result = await flight.command(A.HOLD)
    assert result.ok and result.state is S.HOLD
    assert flight.vehicle.mode is FlightMode.HOLD
    held_at = flight.vehicle.state().position
    await asyncio.sleep(0.6)  # ~5 s at the test clock
    assert distance_m(held_at, flight.vehicle.state().position) < 0.5  # type: ignore[arg-type]
    result = await flight.command(A.RESUME)
    assert result.ok and result.state is S.ENROUTE
    await flight.wait_state(S.COMPLETED)
    states = await flight.states()
    assert states[states.index("hold") + 1] == "enroute"


async def test_resume_without_hold_is_refused_and_changes_nothing(flight: Flight) -> None:
    await fly_to(flight, S.ENROUTE)
    result = await flight.command(A.RESUME)
    assert not result.ok and "only possible in hold" in result.message
    assert flight.controller.state is S.ENROUTE


async def test_land_now_lands_where_it_is_and_aborts(flight: Flight) -> None:
    await fly_to(flight, S.ENROUTE)
    where = flight.vehicle.state().position
    assert (await flight.command(A.LAND)).ok
    await flight.wait_state(S.ABORTED)
    st = flight.vehicle.state()
    assert not st.in_air and distance_m(where, st.position) < 15  # type: ignore[arg-type]
    assert not flight.vehicle.gripper_released


async def test_return_home_brings_the_parcel_back(flight: Flight) -> None:
    await fly_to(flight, S.ENROUTE)
    assert (await flight.command(A.RETURN_HOME)).ok
    await flight.wait_state(S.COMPLETED)
    assert distance_m(flight.vehicle.state().position, HOME) < 0.5  # type: ignore[arg-type]
    final = [e for e in await flight.events() if e.kind is K.STATE_CHANGED][-1]
    assert final.body["parcel_released"] is False


async def test_home_is_set_back_to_dp_1_after_arming_on_the_roof(flight: Flight) -> None:
    """PX4 makes the roof its home when it arms there: the agent sets dp_1 back, after the
    arming and before the return mission starts."""
    await fly_to(flight, S.RETURNING)
    calls = flight.vehicle.calls
    arm_on_roof = len(calls) - 1 - calls[::-1].index("arm")
    assert calls.index("set_home", arm_on_roof) < calls.index("start_mission", arm_on_roof)
    assert distance_m(flight.vehicle.state().home, HOME) < 0.01  # type: ignore[arg-type]


async def test_return_home_on_the_return_leg_lands_at_dp_1(flight: Flight) -> None:
    await fly_to(flight, S.RETURNING)
    assert (await flight.command(A.RETURN_HOME)).ok
    await flight.wait_state(S.COMPLETED)
    assert distance_m(flight.vehicle.state().position, HOME) < 0.5  # type: ignore[arg-type]


async def test_a_failsafe_return_on_the_return_leg_lands_at_dp_1(flight: Flight) -> None:
    """PX4's own return to launch (a datalink or battery failsafe) goes to its home: dp_1."""
    await fly_to(flight, S.RETURNING)
    flight.vehicle.set_mode_externally(FlightMode.RETURN_TO_LAUNCH)
    await flight.wait_state(S.HOLD)
    for _ in range(400):
        st = flight.vehicle.state()
        if not st.in_air and not st.armed:
            break
        await asyncio.sleep(0.05)
    assert distance_m(flight.vehicle.state().position, HOME) < 0.5  # type: ignore[arg-type]


async def test_two_deliveries_back_to_back_without_a_reboot(flight: Flight) -> None:
    await fly_to(flight, S.COMPLETED)
    await flight.assign(assignment(delivery_id=8))
    await flight.wait_state(S.READY)
    [_, second] = await flight.bodies(K.PREFLIGHT)
    assert second["go"], second
    assert (await flight.command(A.START, delivery_id=8)).ok
    await flight.wait_state(S.COMPLETED)
    assert distance_m(flight.vehicle.state().position, HOME) < 0.5  # type: ignore[arg-type]


async def test_a_stale_home_on_dp_1_is_set_to_dp_1_before_ready(flight: Flight) -> None:
    """The autopilot still has the roof as home (it armed there last, the agent was not
    around to set it back): standing on dp_1, the agent makes dp_1 home and goes on."""
    flight.vehicle.home = DESTINATION
    await flight.assign()
    await flight.wait_state(S.READY)
    [body] = await flight.bodies(K.PREFLIGHT)
    assert body["go"], body
    assert distance_m(flight.vehicle.state().home, HOME) < 0.01  # type: ignore[arg-type]


async def test_abort_in_the_air_hands_over_to_return_to_launch(flight: Flight) -> None:
    await fly_to(flight, S.ENROUTE)
    assert (await flight.command(A.ABORT)).ok
    assert flight.controller.state is S.ABORTED
    assert flight.vehicle.mode is FlightMode.RETURN_TO_LAUNCH


async def test_external_mode_change_makes_the_agent_yield_and_report(flight: Flight) -> None:
    await fly_to(flight, S.ENROUTE)
    flight.vehicle.set_mode_externally(FlightMode.POSCTL)
    await flight.wait_state(S.HOLD)
    body = (await flight.bodies(K.EXTERNAL_MODE_CHANGE))[0]
    assert body["flight_mode"] == "POSCTL"
    calls_before = len(flight.vehicle.calls)
    await asyncio.sleep(0.6)
    assert flight.vehicle.mode is FlightMode.POSCTL  # the agent does not fight back
    assert flight.vehicle.calls[calls_before:] == []
    assert (await flight.command(A.RESUME)).ok  # the operator takes it back
    await flight.wait_state(S.COMPLETED)


async def test_a_command_id_is_applied_at_most_once(flight: Flight) -> None:
    await fly_to(flight, S.ENROUTE)
    first = await flight.command(A.HOLD, command_id="same")
    await flight.command(A.RESUME, command_id="resume-1")
    again = await flight.command(A.HOLD, command_id="same")
    assert first == again
    assert flight.controller.state is S.ENROUTE
    assert "same" in await flight.outbox.applied_command_ids()


async def test_a_command_for_another_delivery_is_refused(flight: Flight) -> None:
    await fly_to(flight, S.ENROUTE)
    result = await flight.command(A.LAND, delivery_id=99)
    assert not result.ok and "delivery 99" in result.message
    assert flight.controller.state is S.ENROUTE


async def test_start_before_assignment_is_refused(flight: Flight) -> None:
    result = await flight.command(A.START, delivery_id=None)
    assert not result.ok and flight.controller.state is S.IDLE


async def test_preflight_failure_fails_the_delivery_before_takeoff(flight: Flight) -> None:
    flight.vehicle.battery_pct = 20.0
    await flight.assign(assignment(weight_kg=6.0))
    await flight.wait_state(S.FAILED)
    body = (await flight.bodies(K.PREFLIGHT))[0]
    failed = {c["name"] for c in body["checks"] if not c["ok"]}
    assert failed == {"battery", "payload"}
    assert "upload_mission" not in flight.vehicle.calls and not flight.vehicle.armed


async def test_a_new_delivery_is_accepted_after_a_failed_one(flight: Flight) -> None:
    flight.vehicle.battery_pct = 10.0
    await flight.assign(assignment(delivery_id=1))
    await flight.wait_state(S.FAILED)
    flight.vehicle.battery_pct = 95.0
    await flight.assign(assignment(delivery_id=2))
    await flight.wait_state(S.READY)
    assert flight.controller.delivery_id == 2
    second = [e for e in await flight.events() if e.delivery_id == 2]
    # Nothing of delivery 2 reports delivery 1's end.
    assert S.FAILED not in {e.state for e in second}


async def test_a_take_off_right_after_a_landing_disarms_first_and_arms_afresh(
    flight: Flight,
) -> None:
    """Landed and still armed (PX4 disarms by itself seconds after touchdown, and a mission
    started in that window dies with it, as against PX4 main's SIH): disarm, then arm anew."""
    flight.vehicle.armed = True
    await fly_to(flight, S.ENROUTE)
    calls = flight.vehicle.calls
    assert calls.index("disarm") < calls.index("arm") < calls.index("start_mission")


async def test_a_mission_the_autopilot_disarmed_under_before_take_off_is_armed_again(
    flight: Flight,
) -> None:
    """PX4 disarms a vehicle not in the air within COM_DISARM_PRFLT of arming (10 s, and a
    slow link's retries spent it in the fleet e2e): the started mission sat disarmed on the
    roof until the phase timed out. The take-off arms and starts again, and says so."""
    flight.vehicle.disarm_before_takeoff = 1
    await fly_to(flight, S.ENROUTE)
    calls = flight.vehicle.calls
    assert calls.count("arm") == 2 and calls.count("start_mission") == 2, calls
    warnings = [e for e in await flight.events() if e.kind is K.WARNING]
    assert any("disarmed before the take-off" in e.message for e in warnings), warnings


async def test_a_take_off_disarmed_under_every_time_fails_with_the_reason(flight: Flight) -> None:
    flight.vehicle.disarm_before_takeoff = 10
    await fly_to(flight, S.FAILED)
    errors = await flight.bodies(K.ERROR)
    assert errors[0]["step"] == "take off"
    assert flight.vehicle.calls.count("start_mission") == 3  # the first start and two more


async def test_assignment_while_flying_is_refused(flight: Flight) -> None:
    await fly_to(flight, S.ENROUTE)
    await flight.assign(assignment(delivery_id=8))
    assert flight.controller.delivery_id == 7
    warning = (await flight.bodies(K.WARNING))[-1]
    assert warning["refused_delivery_id"] == 8


async def test_gripper_failure_returns_with_the_parcel(flight: Flight) -> None:
    flight.vehicle.gripper_fails = True
    await fly_to(flight, S.COMPLETED)
    states = await flight.states()
    assert states[states.index("releasing") + 1] == "return_takeoff"
    assert K.PARCEL_RELEASED not in await flight.kinds()
    final = [e for e in await flight.events() if e.kind is K.STATE_CHANGED][-1]
    assert final.body["parcel_released"] is False


async def test_no_go_when_battery_is_below_the_return_reserve(flight: Flight) -> None:
    await fly_to(flight, S.POSITION_LANDING)
    flight.vehicle.battery_pct = 26.0
    await flight.wait_state(S.RETURN_TAKEOFF)
    decision = (await flight.bodies(K.DROP_DECISION))[0]
    assert decision["go"] is False
    assert [c["name"] for c in decision["checks"] if not c["ok"]] == ["battery_return"]
    assert not flight.vehicle.gripper_released


async def test_link_loss_longer_than_the_limit_returns_home_before_the_drop(flight: Flight) -> None:
    await fly_to(flight, S.ENROUTE)
    flight.link_down_s = 31.0
    await flight.wait_state(S.RETURN_HOME)
    body = (await flight.bodies(K.GCS_LINK))[0]
    assert body["action"] == "return_home"


async def test_link_loss_policy_continue_keeps_flying(vehicle, outbox, clock) -> None:  # type: ignore[no-untyped-def]
    flight = Flight(vehicle, outbox, fast_settings(link_loss={"policy": "continue"}), clock)
    await flight.start()
    try:
        flight.link_down_s = 1000.0
        await fly_to(flight, S.COMPLETED)
        assert "return_home" not in await flight.states()
    finally:
        await flight.stop()


async def test_mode_refusal_faults_the_takeoff_on_the_ground(flight: Flight) -> None:
    flight.vehicle.refuse.add("arm")
    await fly_to(flight, S.FAILED)
    errors = await flight.bodies(K.ERROR)
    assert errors[0]["step"] == "arm"
    assert not flight.vehicle.in_air


@pytest.mark.parametrize("state", [S.ENROUTE, S.HOLD])
async def test_agent_restart_in_the_air_holds_and_reports(vehicle, outbox, clock, state: S) -> None:  # type: ignore[no-untyped-def]
    first = Flight(vehicle, outbox, fast_settings(), clock)
    await first.start()
    await fly_to(first, S.ENROUTE)
    if state is S.HOLD:
        await first.command(A.HOLD)
    await first.stop()
    vehicle.set_mode_externally(FlightMode.MISSION)  # it keeps flying while the agent is down

    second = Flight(vehicle, outbox, fast_settings(), clock)
    await second.start()
    try:
        await second.wait_state(S.HOLD)
        await second.wait_for(lambda: vehicle.mode is FlightMode.HOLD, what="the position hold")
        assert vehicle.in_air
        warning = [b for b in await second.bodies(K.WARNING)]
        assert warning and second.controller.delivery_id == 7
        assert (await second.command(A.RESUME)).ok
        await second.wait_state(S.COMPLETED)
        reached = [b["index"] for b in await second.bodies(K.WAYPOINT_REACHED)]
        assert reached[:3] == [0, 1, 2]  # no item reported twice across the restart
    finally:
        await second.stop()


async def test_an_item_flown_past_unaccepted_is_flown_again(flight: Flight) -> None:
    """PX4 left a waypoint passed 3 m too high as current and crept on along the leg."""
    flight.vehicle.fly_past_items = [1]
    await fly_to(flight, S.ENROUTE)
    await flight.wait_state(S.COMPLETED)
    [warning] = await flight.bodies(K.WARNING)
    assert warning["index"] == 1
    calls = flight.vehicle.calls
    assert calls[calls.index("hold") + 1] == "start_mission"  # re-entered: the item afresh
    reached = [b["index"] for b in await flight.bodies(K.WAYPOINT_REACHED)]
    assert reached == [0, 1, 2, 0, 1, 2]  # out and back, each item once
    assert "hold" not in await flight.states()


async def test_an_item_the_autopilot_never_accepts_is_left_to_the_operator(flight: Flight) -> None:
    flight.vehicle.fly_past_items = [1, 1, 1]
    await fly_to(flight, S.ENROUTE)
    await flight.wait_state(S.HOLD)
    messages = [e.message for e in await flight.events() if e.kind is K.WARNING]
    assert len(messages) == 3 and "holding" in messages[-1], messages
    await flight.wait_for(lambda: flight.vehicle.mode is FlightMode.HOLD, what="the hold")
    assert flight.vehicle.in_air


def test_a_waypoint_passed_wide_or_still_ahead_is_not_flown_past() -> None:
    watch = PassedItemWatch(near_m=5.0, away_m=15.0)
    # Passing 8 m to the side of it: never near, so PX4 is still flying to it.
    assert not any(watch.passed(1, d) for d in (40.0, 20.0, 8.0, 20.0, 40.0))
    watch.reset()
    assert not any(watch.passed(2, d) for d in (30.0, 10.0, 2.0, 10.0))  # not far enough yet
    assert watch.passed(2, 17.5)
    assert not watch.passed(3, 30.0)  # the next item: a new approach


@pytest.mark.parametrize(
    ("estimate_off_m", "radius_m", "on_estimate"),
    [(3.0, 5.0, True), (8.0, 5.0, False), (3.0, 0.0, False)],
)
async def test_a_position_landing_flies_to_the_vision_estimate_only_near_dp_n(  # type: ignore[no-untyped-def]
    vehicle, outbox, clock, estimate_off_m: float, radius_m: float, on_estimate: bool
) -> None:
    settings = fast_settings(flight={"position_land_estimate_radius_m": radius_m})
    flight = Flight(vehicle, outbox, settings, clock)
    await flight.start()
    try:
        await flight.assign()
        await flight.wait_state(S.READY)
        ctx = flight.controller.ctx
        dp_n = ctx.require_delivery().destination
        ctx.landing_target = LocalProjection.at(dp_n).to_geo(Ned(0.0, estimate_off_m, 0.0))
        target = PositionLandingPhase(ctx).target()
        assert distance_m(target, ctx.landing_target if on_estimate else dp_n) < 0.01
    finally:
        await flight.stop()
