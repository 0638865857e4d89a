"""Simulated vehicles and their agents as child processes: the one launcher behind
``make demo`` (``scripts/demo.py``) and the end-to-end tests (``tests/support/system.py``).

Each child runs in its own process group with its output in a log file, and is stopped on
exit (killed if it will not stop). What differs between the callers is only what they pass:
the demo gives vehicle ``i`` PX4 SITL's ports of instance ``i`` (API link 14580+i → 14540+i)
so a fleet looks like a PX4 multi-vehicle SITL; the tests give every link a free port.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import signal
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from skydrop_contracts.geo import GeoPoint

REPO_ROOT = Path(__file__).resolve().parents[1]
STOP_TIMEOUT_S = 8.0
#: PX4 SITL instance i: the simulator's API link sends to 14540 + i, where MAVSDK listens.
PX4_AGENT_PORT = 14540
PX4_API_PORT = 14580


class ProcessFailed(RuntimeError):
    pass


@dataclass
class Process:
    """One child process; its output goes to ``log_path``."""

    name: str
    argv: list[str]
    log_path: Path
    env: dict[str, str]
    popen: subprocess.Popen[bytes] | None = None

    def start(self) -> None:
        log = self.log_path.open("ab")
        log.write(f"\n--- start {' '.join(self.argv)}\n".encode())
        log.flush()
        self.popen = subprocess.Popen(
            self.argv,
            cwd=REPO_ROOT,
            env=self.env,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        log.close()

    @property
    def running(self) -> bool:
        return self.popen is not None and self.popen.poll() is None

    def check_alive(self) -> None:
        if self.popen is not None and self.popen.poll() is not None:
            raise ProcessFailed(
                f"{self.name} exited with {self.popen.returncode}; log:\n{self.tail()}"
            )

    def tail(self, lines: int = 60) -> str:
        try:
            return "\n".join(self.log_path.read_text(errors="replace").splitlines()[-lines:])
        except OSError:
            return ""

    def ready(self) -> dict[str, Any] | None:
        """A simulator's ready line (its bound ports), once it has printed it."""
        for line in self.log_path.read_text(errors="replace").splitlines():
            if line.startswith("{") and '"ready"' in line:
                info: dict[str, Any] = json.loads(line)
                return info
        return None

    async def stop(self, sig: int = signal.SIGTERM) -> None:
        """Signal the process group, wait, kill it if it will not go."""
        p = self.popen
        if p is None or p.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.killpg(p.pid, sig)
        with contextlib.suppress(subprocess.TimeoutExpired):
            await asyncio.to_thread(p.wait, STOP_TIMEOUT_S)
        if p.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(p.pid, signal.SIGKILL)
            await asyncio.to_thread(p.wait)

    async def kill(self) -> None:
        """Die at once, as a crash does (no clean shutdown)."""
        await self.stop(signal.SIGKILL)


def child_env(**extra: str) -> dict[str, str]:
    """This environment without the agent's and simulator's own settings, plus ``extra``."""
    env = {
        k: v for k, v in os.environ.items() if not k.startswith(("SKYDROP_AGENT_", "SKYDROP_SIM_"))
    }
    env["PYTHONUNBUFFERED"] = "1"
    env.update(extra)
    return env


def sim_argv(
    world: Path,
    *,
    api_port: int,
    agent_port: int,
    gcs_ports: tuple[int, int] | None,
    instance: int = 0,
    speed: float | None = None,
    home: GeoPoint | None = None,
    camera_fps: float | None = None,
    extra: Sequence[str] = (),
) -> list[str]:
    """``skydrop-sim``: its API link from ``api_port`` to the agent's ``agent_port``; its GCS
    link from and to ``gcs_ports`` (None: no GCS link); its camera and its truth endpoint on
    free ports (the ready line names them, ``Process.ready``)."""
    argv = [sys.executable, "-m", "drone_agent.sim.cli", "--world", str(world)]
    argv += ["--instance", str(instance), "--api-port", str(api_port)]
    argv += ["--api-remote-port", str(agent_port)]
    if gcs_ports is None:
        argv.append("--no-gcs-link")
    else:
        argv += ["--gcs-port", str(gcs_ports[0]), "--gcs-remote-port", str(gcs_ports[1])]
    if speed is not None:
        argv += ["--speed-factor", f"{speed:g}"]
    if home is not None:
        argv += ["--home", f"{home.lat},{home.lon}"]
    argv += ["--camera-port", "0"]
    if camera_fps is not None:
        argv += ["--camera-fps", f"{camera_fps:g}"]
    return [*argv, *extra]


def agent_argv(autopilot_url: str, gcs_url: str, state_dir: Path, camera: str | None) -> list[str]:
    """``skydrop-agent`` on ``autopilot_url`` (MAVSDK), linked to the GCS's agent link; the
    vehicle's token goes in its environment (``SKYDROP_AGENT_TOKEN``), never on its command line."""
    argv = [sys.executable, "-m", "drone_agent.main", "--autopilot", autopilot_url]
    argv += ["--gcs-url", gcs_url, "--state-dir", str(state_dir)]
    return [*argv, *(["--camera", camera] if camera else [])]


def camera_url(port: int) -> str:
    return f"http://127.0.0.1:{port}/stream.mjpg"
