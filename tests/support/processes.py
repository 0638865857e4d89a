"""Child processes of the end-to-end tests and waiting on them. The processes themselves
(each in its own process group, its output in a log file, stopped on exit and killed if it
will not stop) are ``scripts.fleet.Process``, the demo's launcher too."""

from __future__ import annotations

import asyncio
import time
from collections.abc import Awaitable, Callable, Sequence
from pathlib import Path

from scripts.fleet import REPO_ROOT, Process, ProcessFailed

__all__ = ["REPO_ROOT", "Process", "ProcessFailed", "run_once", "wait_until"]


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
