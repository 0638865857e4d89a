"""The vision landing wired into the delivery: L(dp_n) and L(dp_1) on the marker, the fallbacks, snapshots.

The kinematic vehicle flies; the camera is a steady frame source and a
detector that projects the markers' true points through the real fisheye
model (``fake_camera``), so the agent's real ``PrecisionLander``, its
geolocation and the phases around it run as in flight.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from pathlib import Path

import cv2
import numpy as np
import pytest

from drone_agent.camera import Camera
from drone_agent.mission.vision_landing import VisionLanding, _Detected
from drone_agent.outbox import Outbox
from drone_agent.vehicle.base import VehicleState
from drone_agent.vision.config import LandingConfig
from drone_agent.vision.fisheye import CameraCalibration, rotation_from_rpy
from skydrop_contracts.enums import AgentState as S
from skydrop_contracts.enums import CommandAction as A
from skydrop_contracts.enums import EventKind as K
from skydrop_contracts.geo import GeoPoint, distance_m
from skydrop_contracts.link import AssignDelivery, LandingSettings

from ..conftest import (
    DESTINATION,
    HOME,
    ROOF_ALT,
    FastClock,
    Flight,
    assignment,
    fast_settings,
    offset,
    surface,
)
from ..fake_camera import BlankSource, MarkerProjector
from ..fake_vehicle import RANGEFINDER_ABOVE_COM_M, FakeVehicle

#: The clock runs this much faster than real time; frames come at 60 Hz of real time.
VISION_SPEEDUP = 8.0
#: The marker really lies 2 m off the surveyed dp_n (a position landing would miss it).
MARKER = offset(81.2, 61.6, DESTINATION.alt_amsl)


class Rig:
    def __init__(self, flight: Flight, source: BlankSource, detector: MarkerProjector) -> None:
        self.flight = flight
        self.source = source
        self.detector = detector


async def make_rig(
    tmp_path: Path,
    markers: list[GeoPoint],
    *,
    fail_after: int | None = None,
    speedup: float = VISION_SPEEDUP,
    **settings: dict[str, object],
) -> AsyncIterator[Rig]:
    clock = FastClock(speedup)
    vehicle = FakeVehicle(HOME, clock, surface)
    await vehicle.connect()
    outbox = await Outbox.open(tmp_path / "agent.sqlite3")
    calibration = CameraCalibration.load()

    def pose() -> tuple[GeoPoint, np.ndarray] | None:
        st = vehicle.state()
        return None if st.position is None else (st.position, rotation_from_rpy(0.0, 0.0, 0.0))

    source = BlankSource(fail_after=fail_after, pose=pose)
    detector = MarkerProjector(calibration, markers, source.pose_of)
    agent_settings = fast_settings(
        landing={
            "acquire_timeout_s": 3.0,
            "rangefinder_position_body_m": (0.0, 0.0, -RANGEFINDER_ABOVE_COM_M),
            **settings.pop("landing", {}),
        },
        **settings,
    )
    vision = VisionLanding(
        Camera(lambda: source, detector, idle_close_s=1.0),
        calibration,
        agent_settings.landing,
    )
    flight = Flight(vehicle, outbox, agent_settings, clock, vision)
    await flight.start()
    try:
        yield Rig(flight, source, detector)
    finally:
        await flight.stop()
        await vision.close()
        await vehicle.close()
        await outbox.close()


@pytest.fixture
async def rig(tmp_path: Path) -> AsyncIterator[Rig]:
    async for r in make_rig(tmp_path, [MARKER, HOME]):
        yield r


async def deliver(flight: Flight, message: AssignDelivery | None = None) -> None:
    await flight.assign(message)
    await flight.wait_state(S.READY)
    assert (await flight.command(A.START)).ok
    await flight.wait_state(S.COMPLETED, timeout_s=60)


def horizontal_m(a: GeoPoint, b: GeoPoint) -> float:
    return distance_m(
        GeoPoint(lat=a.lat, lon=a.lon, alt_amsl=0), GeoPoint(lat=b.lat, lon=b.lon, alt_amsl=0)
    )


async def test_lands_on_the_marker_by_vision_at_the_destination_and_at_home(rig: Rig) -> None:
    flight = rig.flight
    landed_at: list[GeoPoint] = []

    async def watch() -> None:
        while True:
            if flight.controller.state is S.LANDED and not landed_at:
                landed_at.append(flight.vehicle.state().position)  # type: ignore[arg-type]
            await asyncio.sleep(0.01)

    watcher = asyncio.create_task(watch())
    try:
        await deliver(flight)
    finally:
        watcher.cancel()
    states = await flight.states()
    assert states[states.index("approach") + 1] == "precision_landing"
    assert "position_landing" not in states
    # On the marker, 2 m from the surveyed dp_n: the vision landing, not the point.
    assert horizontal_m(landed_at[0], MARKER) < 0.05
    assert horizontal_m(landed_at[0], DESTINATION) > 1.5
    events = await flight.events()
    dest = [e for e in events if e.body.get("point") == "destination"]
    kinds = [e.kind for e in dest]
    assert (
        kinds.index(K.LANDING_DECISION)
        < kinds.index(K.MARKER_DETECTED)
        < kinds.index(K.LANDING_ESTIMATE)
        < kinds.index(K.LANDING_RESULT)
    )
    estimates = [e.body for e in dest if e.kind is K.LANDING_ESTIMATE]
    heights = [b["height_m"] for b in estimates]
    assert heights[0] == max(heights) > 5  # from the approach height ...
    assert (
        min(heights) <= 0.5 and len([h for h in heights if h <= 0.5]) >= 2
    )  # Figure 7's reference
    # A perfect detector: each frame shows the pose it was taken in, and the agent pairs it with
    # its pose interpolated to that instant, even while it speeds toward the pad at 2.5 m/s on a
    # clock 8 times real time (a frame paired with the control step before it was 0.4 m off).
    for b in estimates:
        error = horizontal_m(GeoPoint(lat=b["lat_deg"], lon=b["lon_deg"], alt_amsl=0), MARKER)
        assert error < 0.1
    result = next(e.body for e in dest if e.kind is K.LANDING_RESULT)
    assert result["method"] == "vision" and result["detector"] == "projector"
    assert result["target_error_m"] < 0.2 and result["estimate_from_point_m"] > 1.5
    assert result["frames_detected"] > 0 and result["paper_rmse_m"] is not None
    # Every fix is counted under the detector that made it (the projector's detections name none).
    assert result["fixes_by_detector"] == {"projector": result["frames_detected"]}
    decision = (await flight.bodies(K.DROP_DECISION))[0]
    assert decision["go"] is True  # within the default 0.5 m of the estimate
    # dp_1 has a marker too: the home landing is a vision landing as well, without Figure 7 events.
    home = [e for e in events if e.body.get("point") == "home"]
    assert K.MARKER_DETECTED in [e.kind for e in home]
    assert not [e for e in home if e.kind in (K.LANDING_ESTIMATE, K.LANDING_RESULT)]
    assert horizontal_m(flight.vehicle.state().position, HOME) < 0.05  # type: ignore[arg-type]
    assert flight.vehicle.calls.count("start_offboard") == 2
    assert "land" not in flight.vehicle.calls  # both touchdowns by offboard descent
    assert rig.detector.frames > 20


async def test_the_touchdown_is_where_the_vehicle_met_the_pad_not_where_px4_said_landed(
    rig: Rig,
) -> None:
    """PX4 says landed seconds after the vehicle sits on the pad (SIH in offboard: 5 s), and its
    position estimate moves meanwhile (4 cm/s) though the vehicle does not. The landing reports,
    and the drop judges, the touchdown, not the estimate seconds later."""
    flight = rig.flight
    flight.vehicle.land_detect_s = 3.0
    flight.vehicle.ground_drift_ne_m_s = (0.1, 0.0)
    await deliver(flight)
    landed = [e.body for e in await flight.events() if e.kind is K.LANDED]
    destination = GeoPoint(lat=landed[0]["lat_deg"], lon=landed[0]["lon_deg"], alt_amsl=0)
    assert horizontal_m(destination, MARKER) < 0.05  # the estimate went 0.3 m on meanwhile
    result = next(e.body for e in await flight.events() if e.kind is K.LANDING_RESULT)
    assert result["target_error_m"] < 0.05 and result["gps_target_error_m"] < 0.05
    decision = (await flight.bodies(K.DROP_DECISION))[0]
    assert decision["go"] is True


async def test_no_marker_means_a_position_landing_on_the_point_after_the_search_time(
    tmp_path: Path,
) -> None:
    async for rig in make_rig(tmp_path, [], speedup=16.0):
        flight = rig.flight
        await deliver(flight)
        states = await flight.states()
        assert states[states.index("approach") + 1] == "position_landing"
        decisions = [
            b for b in await flight.bodies(K.LANDING_DECISION) if b.get("point") == "destination"
        ]
        assert [d["decision"] for d in decisions] == ["acquire", "position_land"]
        assert decisions[1]["reason"] == "marker_not_found"
        result = (await flight.bodies(K.LANDING_RESULT))[0]
        assert result["method"] == "position" and result["target"] == "dp_n"
        assert K.MARKER_DETECTED not in await flight.kinds()
        assert flight.vehicle.calls.count("land") == 2  # dp_n and dp_1 by position


async def test_a_camera_that_fails_is_reported_and_the_landing_falls_back_to_position(
    tmp_path: Path,
) -> None:
    async for rig in make_rig(tmp_path, [MARKER], fail_after=0, speedup=16.0):
        flight = rig.flight
        await deliver(flight)
        warnings = [e.message for e in await flight.events() if e.kind is K.WARNING]
        assert any("camera failed" in w and "camera unplugged" in w for w in warnings)
        states = await flight.states()
        assert states[states.index("approach") + 1] == "position_landing"


async def test_vision_off_for_the_delivery_lands_by_position_without_offboard(
    tmp_path: Path,
) -> None:
    async for rig in make_rig(tmp_path, [MARKER, HOME], speedup=16.0):
        message = assignment().model_copy(update={"landing": LandingSettings(use_vision=False)})
        await deliver(rig.flight, message)
        assert "start_offboard" not in rig.flight.vehicle.calls
        decision = next(
            b
            for b in await rig.flight.bodies(K.LANDING_DECISION)
            if b.get("point") == "destination"
        )
        assert decision["reason"] == "vision disabled for this delivery"
        assert rig.detector.frames == 0


async def test_hold_in_the_precision_landing_and_resume_lands_on_the_marker(rig: Rig) -> None:
    flight = rig.flight
    await flight.assign()
    await flight.wait_state(S.READY)
    assert (await flight.command(A.START)).ok
    await flight.wait_state(S.PRECISION_LANDING, timeout_s=30)
    await flight.wait_for(
        lambda: (flight.vehicle.state().alt_rel_m or 0) < DESTINATION.alt_amsl - HOME.alt_amsl + 7,
        what="the descent",
    )
    assert (await flight.command(A.HOLD)).ok
    assert flight.vehicle.mode.value == "HOLD"
    assert (await flight.command(A.RESUME)).ok
    await flight.wait_state(S.LANDED, timeout_s=30)
    assert horizontal_m(flight.vehicle.state().position, MARKER) < 0.2  # type: ignore[arg-type]


async def test_a_snapshot_is_a_jpeg_of_the_frame_with_the_detection_drawn(rig: Rig) -> None:
    rig.flight.vehicle.place(offset(81.2, 61.6, DESTINATION.alt_amsl + 8), in_air=True)
    vision = rig.flight.ctx.vision
    assert vision is not None
    picture = await vision.picture("test")
    assert picture is not None
    image = cv2.imdecode(np.frombuffer(picture.jpeg, np.uint8), cv2.IMREAD_COLOR)
    assert image is not None
    assert image.shape[1] == picture.width and image.shape[0] == picture.height <= 720
    assert picture.detection_score == pytest.approx(0.99)
    x0, y0, x1, y1 = picture.detection_box_px  # type: ignore[misc]
    assert 0 < x0 < x1 < picture.width and 0 < y0 < y1 < picture.height
    # The camera is opened for it and closed again once idle (no stream while nobody watches).
    assert rig.source.opened == 1
    await asyncio.sleep(2.0)
    assert vision.camera._source is None


def test_the_lost_marker_timers_follow_a_slow_camera() -> None:
    """A detector slower than the lost timer would read every gap between frames as a lost marker."""
    t = [0.0]
    calibration = CameraCalibration.load()
    vision = VisionLanding(
        Camera(BlankSource, MarkerProjector(calibration, [], lambda image: None)),
        calibration,
        LandingConfig(lost_hold_after_s=0.5, lost_climb_after_s=3.0),
    )
    run = vision.begin(DESTINATION, FakeVehicle(HOME, lambda: t[0]).state, lambda: t[0])
    for t[0] in (0.0, 0.4, 0.8, 1.2):
        run._measure_frame_period(t[0])
    assert run.frame_period_s == pytest.approx(0.4)
    assert run.lander.config.lost_hold_after_s == pytest.approx(1.2)  # three frames without it
    assert run.lander.config.lost_climb_after_s == pytest.approx(3.7)  # the same margin after
    fast = vision.begin(DESTINATION, FakeVehicle(HOME, lambda: t[0]).state, lambda: t[0])
    for t[0] in (2.0, 2.03, 2.06):
        fast._measure_frame_period(t[0])
    assert fast.lander.config.lost_hold_after_s == 0.5  # a camera fast enough keeps the setting


@pytest.mark.parametrize("speed_factor", [1.0, 5.0])
def test_the_lander_runs_on_the_vehicles_clock(speed_factor: float) -> None:
    """A simulator sped up: unseen, the marker estimate stays put while the vehicle flies on.

    The relative filter dead-reckons with the vehicle's velocity; on the agent's clock a sim
    running 5x would move the estimate along with the vehicle (the e2e landings wandered off).
    """
    calibration = CameraCalibration.load()
    wall = [0.0]
    east = [0.0]
    vehicle_speed_m_s = 1.0

    def state() -> VehicleState:
        return VehicleState(
            connected=True,
            position=offset(80.0, 60.0 + east[0], ROOF_ALT + 10.0),
            vel_ned_m_s=(0.0, vehicle_speed_m_s, 0.0),
            attitude_rpy_rad=(0.0, 0.0, 0.0),
            time_boot_s=100.0 + speed_factor * wall[0],
            range_m=10.2,
        )

    def pose() -> tuple[GeoPoint, np.ndarray]:
        st = state()
        assert st.position is not None
        return st.position, rotation_from_rpy(0.0, 0.0, 0.0)

    projector = MarkerProjector(calibration, [MARKER], lambda image: pose())
    vision = VisionLanding(Camera(BlankSource, projector), calibration, LandingConfig())
    run = vision.begin(DESTINATION, state, lambda: wall[0])
    first = run.sample()
    assert first is not None and first.t_s == pytest.approx(100.0)  # the autopilot's time
    run._pending = _Detected(first, projector.detect(np.zeros((1, 1, 3), np.uint8)), [])
    seen = run.step(first)
    assert seen.detected and seen.estimate_geo is not None
    assert horizontal_m(seen.estimate_geo, MARKER) < 0.1
    for _ in range(40):  # the vehicle flies 2 m east, the marker unseen
        wall[0] += 0.01
        east[0] += vehicle_speed_m_s * 0.01 * speed_factor
        step = run.step(run.sample())  # type: ignore[arg-type]
    assert not step.detected and step.estimate_geo is not None
    assert east[0] == pytest.approx(0.4 * speed_factor)
    assert horizontal_m(step.estimate_geo, MARKER) < 0.1
