"""Run ``skydrop-sim`` as a real process on free UDP ports, talk to it with MAVSDK and pymavlink.

``sim_process(...)`` starts one vehicle (speed factor 4, health checks after
2 simulated seconds unless told otherwise) and yields a ``SimHandle``: the
MAVSDK URL of its API link, its truth endpoint, and a ``GcsMonitor`` — a
pymavlink ground station on the vehicle's GCS link that records every message
(MISSION_ITEM_REACHED, STATUSTEXT, HEARTBEAT...) and can send raw MAVLink the
way a misbehaving client would.
"""

from __future__ import annotations

import asyncio
import contextlib
import ctypes
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import AsyncIterator, Callable, Iterator
from dataclasses import dataclass
from typing import Any

import httpx
import pytest
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk, System
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mav

from drone_agent.vehicle.mavsdk import MavsdkVehicle
from tests.support.processes import REPO_ROOT
from tests.support.services import free_port

SPEED = 4.0


class GcsMonitor(threading.Thread):
    def __init__(self, port: int) -> None:
        super().__init__(daemon=True)
        self.conn = mavutil.mavlink_connection(
            f"udpin:127.0.0.1:{port}", source_system=250, source_component=190
        )
        # The GCS link streams several hundred datagrams a second at SPEED; a loaded CI machine can
        # starve this thread for a moment, and the default 208 KiB buffer then drops what the test
        # waits for (a late COMMAND_ACK is sent once). 4 MiB is net.core.rmem_max here.
        self.conn.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
        self.messages: list[tuple[float, Any]] = []
        self._lock = threading.Lock()
        self._stopping = threading.Event()

    def run(self) -> None:
        last_hb = 0.0
        while not self._stopping.is_set():
            if time.monotonic() - last_hb > 0.5:
                with contextlib.suppress(Exception):  # nothing to send to before the first packet
                    self.conn.mav.heartbeat_send(
                        mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0
                    )
                last_hb = time.monotonic()
            msg = self.conn.recv_match(blocking=True, timeout=0.1)
            if msg is not None and msg.get_type() != "BAD_DATA":
                with self._lock:
                    self.messages.append((time.monotonic(), msg))

    def stop(self) -> None:
        self._stopping.set()
        self.join(timeout=2)
        self.conn.close()

    def of_type(self, name: str, since: float = 0.0) -> list[Any]:
        with self._lock:
            return [m for t, m in self.messages if m.get_type() == name and t >= since]

    def wait_for(
        self,
        name: str,
        predicate: Callable[[Any], bool] = lambda m: True,
        timeout: float = 10.0,
        since: float = 0.0,
    ) -> Any:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for m in self.of_type(name, since):
                if predicate(m):
                    return m
            time.sleep(0.05)
        raise AssertionError(f"no {name} matching within {timeout} s")

    def command(self, command: int, *params: float, timeout: float = 15.0) -> Any:
        p = list(params) + [0.0] * (7 - len(params))
        self.wait_for(
            "HEARTBEAT", timeout=timeout
        )  # a udpin socket can answer only once it heard the vehicle
        since = time.monotonic()
        self.conn.mav.command_long_send(1, 1, command, 0, *p)
        return self.wait_for("COMMAND_ACK", lambda m: m.command == command, timeout, since)

    def send_raw(self, data: bytes) -> None:
        self.conn.port.sendto(data, self.conn.last_address)

    def mode(self) -> int:
        hb = [m for m in self.of_type("HEARTBEAT") if m.get_srcComponent() == 1]
        return int(hb[-1].custom_mode)


@dataclass
class SimHandle:
    proc: subprocess.Popen[str]
    api_url: str
    api_local_port: int
    truth_url: str
    camera_port: int | None
    gcs: GcsMonitor

    def truth(self) -> dict[str, Any]:
        return httpx.get(self.truth_url, timeout=5).json()


def _die_with_parent() -> None:
    """Linux PR_SET_PDEATHSIG: the simulator gets SIGTERM if the test process dies (e.g. a MAVSDK crash)."""
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)


def _udp_port() -> int:
    return free_port(socket.SOCK_DGRAM)


@contextlib.contextmanager
def sim_process(*args: str, speed: float = SPEED, health_s: float = 2.0) -> Iterator[SimHandle]:
    api_local, api_remote, gcs_local, gcs_remote = (_udp_port() for _ in range(4))
    cmd = [
        sys.executable, "-m", "drone_agent.sim.cli",
        "--speed-factor", str(speed), "--health-checks-s", str(health_s), "--no-camera",
        "--api-port", str(api_local), "--api-remote-port", str(api_remote),
        "--gcs-port", str(gcs_local), "--gcs-remote-port", str(gcs_remote),
        "--truth-port", "0", "--log-level", "warning", *args,
    ]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    env.pop("PX4_SIM_SPEED_FACTOR", None)
    gcs = GcsMonitor(gcs_remote)
    gcs.start()
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        env=env,
        cwd=REPO_ROOT,
        preexec_fn=_die_with_parent,
    )
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        if not line:
            raise AssertionError(
                f"skydrop-sim did not start: {proc.stderr.read() if proc.stderr else ''}"
            )
        ready = json.loads(line)
        assert ready["event"] == "ready"
        yield SimHandle(
            proc=proc,
            api_url=f"udpin://0.0.0.0:{api_remote}",
            api_local_port=api_local,
            truth_url=f"http://127.0.0.1:{ready['truth_port']}/truth",
            camera_port=ready["camera_port"],
            gcs=gcs,
        )
        assert proc.poll() is None, "the simulator died during the test"
    finally:
        gcs.stop()
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


@pytest.fixture(scope="module")
def sim() -> Iterator[SimHandle]:
    """One vehicle shared by a test module (tests that need a fresh one start their own)."""
    with sim_process() as handle:
        yield handle


@contextlib.asynccontextmanager
async def agent_vehicle(url: str) -> AsyncIterator[MavsdkVehicle]:
    """The agent's own MAVSDK adapter on ``url``, connected and past the boot's health checks."""
    vehicle = MavsdkVehicle(url)
    try:
        assert (await vehicle.connect()).ok
        for _ in range(100):
            if vehicle.state().armable:
                break
            await asyncio.sleep(0.1)
        yield vehicle
    finally:
        await vehicle.close()


@contextlib.asynccontextmanager
async def mavsdk_system(url: str) -> AsyncIterator[System]:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(url)
        system = await sdk.first_autopilot(timeout_s=15.0)
        assert system is not None, "no autopilot appeared"
        yield system
