"""Reads the simulated drone's flight mode over MAVLink, as a second ground station
would: HEARTBEATs on the sim's GCS link, PX4's custom mode decoded."""

from __future__ import annotations

import threading
import time

from pymavlink import mavutil

from drone_agent.sim.autopilot.modes import NavState, split_custom_mode


def px4_mode(custom_mode: int) -> str:
    """The mode's name as operators know it (HOLD, MISSION, RTL, ...), else PX4's main/sub."""
    state = NavState.decode(custom_mode)
    if state is not None:
        return state.operator_name
    main, sub = split_custom_mode(custom_mode)
    return f"{main}/{sub}"


class ModeWatch:
    """The latest flight mode heard from the autopilot (system 1, component 1)."""

    def __init__(self, udp_port: int) -> None:
        self._conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{udp_port}", source_system=250)
        self.mode: str | None = None
        self.seen: list[str] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="mavlink-watch", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            msg = self._conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
            if msg is None or msg.get_srcSystem() != 1 or msg.get_srcComponent() != 1:
                continue
            self.mode = px4_mode(msg.custom_mode)
            if not self.seen or self.seen[-1] != self.mode:
                self.seen.append(self.mode)

    def wait_for(self, mode: str, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while self.mode != mode:
            if time.monotonic() > deadline:
                raise TimeoutError(
                    f"the autopilot did not report {mode} in {timeout_s:g} s; modes seen: {self.seen}"
                )
            time.sleep(0.05)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2)
        self._conn.close()
