"""Child processes of the end-to-end tests: each in its own process group with its output in
a log file, stopped on exit and killed if it will not stop; and waiting on them."""

from __future__ import annotations

import asyncio
import contextlib
import os
import signal
import subprocess
import time
from collections.abc import Awaitable, Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]
STOP_TIMEOUT_S = 8.0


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


async def wait_until(
    what: str,
    check: Callable[[], Awaitable[bool]],
    timeout_s: float,
    processes: Sequence[Process] = (),
    interval_s: float = 0.1,
) -> None:
    """Poll ``check`` until true; fail early (with its log) if one of ``processes`` dies."""
    deadline = time.monotonic() + timeout_s
    while True:
        for p in processes:
            p.check_alive()
        if await check():
            return
        if time.monotonic() > deadline:
            logs = "\n".join(f"--- {p.name}:\n{p.tail()}" for p in processes)
            raise TimeoutError(f"timed out after {timeout_s:.0f} s waiting for {what}\n{logs}")
        await asyncio.sleep(interval_s)


async def run_once(
    argv: list[str], env: dict[str, str], log_path: Path, stdin: str | None = None
) -> None:
    proc = await asyncio.create_subprocess_exec(
        *argv,
        cwd=REPO_ROOT,
        env=env,
        stdin=asyncio.subprocess.PIPE if stdin is not None else asyncio.subprocess.DEVNULL,
        stdout=asyncio.subprocess.PIPE,
        stderr=asyncio.subprocess.STDOUT,
    )
    out, _ = await proc.communicate(stdin.encode() if stdin is not None else None)
    with log_path.open("ab") as log:
        log.write(out)
    if proc.returncode != 0:
        raise ProcessFailed(
            f"{' '.join(argv)} failed ({proc.returncode}):\n{out.decode(errors='replace')}"
        )
