"""The agent's commands over a link that loses the autopilot's answers: MAVSDK gives up after
its own retransmissions (its ``TIMEOUT``), and a vehicle that did get the command must not be
taken for one that refused it. Four vehicles and their agents on two loaded cores lost a go-to's
and a landing's ACKs this way and failed their deliveries."""

from __future__ import annotations

import contextlib
import time
from collections.abc import AsyncIterator

import pytest
from pymavlink.dialects.v20 import common as mav

from drone_agent.sim.world import World
from drone_agent.vehicle.mavsdk import MavsdkVehicle
from drone_agent.vehicle.mavsdk.calls import COMMAND_ATTEMPTS
from skydrop_contracts.geo import GeoPoint
from tests.drone_agent.sim.conftest import _udp_port, agent_vehicle, sim_process
from tests.support.udp_relay import AckLosingRelay

HOME = World.load().origin


@contextlib.asynccontextmanager
async def lossy_vehicle(command: int) -> AsyncIterator[tuple[MavsdkVehicle, AckLosingRelay]]:
    """A vehicle whose answers to ``command`` pass the relay; the test sets how many are lost
    (``relay.set_losses``) before it sends the first."""
    client_port = _udp_port()
    relay = AckLosingRelay(client_port, command)
    relay.start()
    try:
        with sim_process("--api-remote-port", str(relay.port), speed=1.0):
            async with agent_vehicle(f"udpin://0.0.0.0:{client_port}") as vehicle:
                yield vehicle, relay
    finally:
        relay.stop()


@pytest.fixture
async def lossy() -> AsyncIterator[tuple[MavsdkVehicle, AckLosingRelay]]:
    async with lossy_vehicle(mav.MAV_CMD_DO_REPOSITION) as both:
        yield both


NEARBY = GeoPoint(lat=HOME.lat + 1e-5, lon=HOME.lon, alt_amsl=HOME.alt_amsl + 5.0)


async def test_a_command_whose_answers_were_lost_is_sent_again_until_answered(
    lossy: tuple[MavsdkVehicle, AckLosingRelay],
) -> None:
    vehicle, relay = lossy
    # More answers lost than MAVSDK sends on its own before it reports TIMEOUT.
    relay.set_losses(6)
    result = await vehicle.goto(NEARBY)
    assert result.ok, result.message
    assert relay.lost == 6
    assert relay.sent > 6  # the agent's later try got through


async def test_a_command_never_answered_fails_after_the_agents_tries_within_its_timeout(
    lossy: tuple[MavsdkVehicle, AckLosingRelay],
) -> None:
    vehicle, relay = lossy
    relay.set_losses(None)
    t0 = time.monotonic()
    result = await vehicle.goto(NEARBY)
    assert not result.ok
    assert "TIMEOUT" in result.message or "no answer" in result.message, result.message
    assert time.monotonic() - t0 < 12.0
    # MAVSDK sends each try with its own retransmissions (4 sends in all in 4.0).
    assert relay.sent >= 2 * COMMAND_ATTEMPTS


async def test_a_release_whose_final_answer_was_lost_is_sent_again_and_confirmed() -> None:
    async with lossy_vehicle(mav.MAV_CMD_DO_GRIPPER) as (vehicle, relay):
        relay.set_losses(1, skip=1)  # IN_PROGRESS arrives; the ACCEPTED after PD_GRIPPER_TO is lost
        released = await vehicle.release_payload(1)
        assert released.ok, released.message
        assert (relay.lost, relay.sent) == (1, 2)  # the second send was answered at once
