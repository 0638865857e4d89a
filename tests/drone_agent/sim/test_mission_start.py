"""The agent's mission start over MAVSDK against ``skydrop-sim`` in real time: PX4 refuses
mission mode until its navigator has taken a new upload in (0.1-0.2 s after the ACK on SITL,
where five immediate retries were all refused and a delivery failed at take-off)."""

from __future__ import annotations

from drone_agent.sim.world import World
from drone_agent.vehicle.base import MissionItem, NavCommand
from skydrop_contracts.geo import GeoPoint
from tests.drone_agent.sim.conftest import agent_vehicle, sim_process

HOME = World.load().origin


async def test_a_start_right_after_the_upload_is_retried_until_the_autopilot_takes_it() -> None:
    with sim_process(speed=1.0) as sim:
        async with agent_vehicle(sim.api_url) as vehicle:
            assert (await vehicle.arm()).ok
            up = GeoPoint(lat=HOME.lat, lon=HOME.lon, alt_amsl=HOME.alt_amsl + 5.0)
            assert (await vehicle.upload_mission([MissionItem(NavCommand.TAKEOFF, up)])).ok
            started = await vehicle.start_mission()  # at once, as the take-off phase does
            assert started.ok, started.message
            assert started.message == "mission mode after 2 attempt(s)"  # the first was refused
            assert (await vehicle.land()).ok
