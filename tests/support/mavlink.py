"""What an external autopilot says of itself over MAVLink, read as a second ground station."""

from __future__ import annotations

import threading
import time
from typing import Any

from pymavlink import mavutil

from drone_agent.sim.autopilot.modes import NavState, split_custom_mode


class MavlinkObserver:
    """What an external autopilot reports of itself on its GCS link (PX4 SITL sends it to UDP 14550).

    The tests' stand-in for the simulator's ground truth: ``view()`` has the same keys as the
    sim's ``/truth`` for position, velocity, time, being on the ground and the navigation state,
    in PX4's local frame (NED metres about its EKF origin, the home it booted at).

    A thread reads the link all the time: read only when looked at, the socket's buffer fills
    up while a test waits, the kernel drops what comes after, and the view is seconds old.
    """

    def __init__(self, port: int) -> None:
        #: Also a second MAVLink client of the autopilot (a pilot's GCS) for the tests to send
        #: from; only the observer's thread receives on it.
        self.connection = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=251)
        self._latest: dict[str, Any] = {}
        self._lock = threading.Lock()
        self._closed = threading.Event()
        self._reader = threading.Thread(target=self._read, name="mavlink-observer", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        while not self._closed.is_set():
            try:
                msg = self.connection.recv_match(blocking=True, timeout=0.2)
            except OSError:
                return  # closed under us
            if msg is None:
                continue
            kind = msg.get_type()
            if kind == "HEARTBEAT" and msg.get_srcComponent() != 1:
                continue  # the autopilot's heartbeat, not another component's
            with self._lock:
                self._latest[kind] = msg

    def view(self) -> dict[str, Any]:
        deadline = time.monotonic() + 5.0  # the landed state and heartbeat come at 1 Hz
        while True:
            with self._lock:
                pos = self._latest.get("LOCAL_POSITION_NED")
                ext = self._latest.get("EXTENDED_SYS_STATE")
                heartbeat = self._latest.get("HEARTBEAT")
            if pos is not None and ext is not None and heartbeat is not None:
                break
            if time.monotonic() > deadline:
                raise RuntimeError("no position, landed state or heartbeat from the autopilot")
            time.sleep(0.1)
        nav_state = NavState.decode(heartbeat.custom_mode)
        main, sub = split_custom_mode(heartbeat.custom_mode)
        return {
            "time_s": pos.time_boot_ms / 1000.0,
            "position_ned_m": [pos.x, pos.y, pos.z],
            "velocity_ned_m_s": [pos.vx, pos.vy, pos.vz],
            "on_ground": ext.landed_state == mavutil.mavlink.MAV_LANDED_STATE_ON_GROUND,
            "nav_state": nav_state.name if nav_state else f"{main}.{sub}",
        }

    def close(self) -> None:
        self._closed.set()
        self._reader.join(timeout=2.0)
        self.connection.close()
