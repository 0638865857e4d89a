"""The agent's durable store: the event outbox, applied commands, the mission state.

One SQLite file (``<state_dir>/agent.sqlite3``), written before anything is
sent, so a dropped link or an agent restart loses nothing:

* ``outbox``: every event (and delivery-confirmation snapshot) in the order it
  was made, kept until the GCS acks its id; sent again on every reconnect.
  Event ``seq`` is an agent-wide counter that survives restarts.
* ``commands``: the result of every command id the agent has applied (the last
  1000, sent in ``hello``), so a resent command is answered, not re-applied.
* ``kv``: the mission state the controller saves at every transition.
"""

from __future__ import annotations

import asyncio
import json
import time
from pathlib import Path
from typing import Any

import aiosqlite

from skydrop_contracts.enums import AgentState, EventKind
from skydrop_contracts.link import CommandResult, Event, Snapshot

KEEP_COMMANDS = 1000

_SCHEMA = """
CREATE TABLE IF NOT EXISTS outbox (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    id TEXT NOT NULL UNIQUE,
    payload TEXT NOT NULL,
    created_at REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS commands (
    command_id TEXT PRIMARY KEY,
    result TEXT NOT NULL,
    at REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS kv (key TEXT PRIMARY KEY, value TEXT NOT NULL);
"""


class Outbox:
    def __init__(self, db: aiosqlite.Connection) -> None:
        self._db = db
        self._lock = asyncio.Lock()

    @classmethod
    async def open(cls, path: Path) -> Outbox:
        path.parent.mkdir(parents=True, exist_ok=True)
        db = await aiosqlite.connect(path)
        await db.execute("PRAGMA journal_mode=WAL")
        await db.execute("PRAGMA synchronous=NORMAL")
        await db.executescript(_SCHEMA)
        await db.commit()
        return cls(db)

    async def close(self) -> None:
        await self._db.close()

    # ----------------------------------------------------------------- outbox

    async def add_event(
        self,
        kind: EventKind,
        state: AgentState,
        delivery_id: int | None,
        message: str,
        body: dict[str, Any],
    ) -> Event:
        """Make the next event (its ``seq`` from the persistent counter) and store it."""
        async with self._lock:
            seq = int(await self._get("event_seq") or 0) + 1
            event = Event(
                seq=seq,
                kind=kind,
                state=state,
                delivery_id=delivery_id,
                message=message[:1000],
                body=body,
            )
            await self._db.execute(
                "INSERT OR REPLACE INTO kv(key, value) VALUES ('event_seq', ?)", (str(seq),)
            )
            await self._insert(event.id, event.model_dump_json())
            await self._db.commit()
        return event

    async def add_snapshot(self, snapshot: Snapshot) -> None:
        async with self._lock:
            await self._insert(snapshot.id, snapshot.model_dump_json())
            await self._db.commit()

    async def _insert(self, message_id: str, payload: str) -> None:
        await self._db.execute(
            "INSERT INTO outbox(id, payload, created_at) VALUES (?, ?, ?)",
            (message_id, payload, time.time()),
        )

    async def pending(self, limit: int = 500) -> list[tuple[str, str]]:
        """(id, JSON) of unacked messages, oldest first."""
        async with self._db.execute(
            "SELECT id, payload FROM outbox ORDER BY seq LIMIT ?", (limit,)
        ) as cur:
            return [(row[0], row[1]) async for row in cur]

    async def pending_count(self) -> int:
        async with self._db.execute("SELECT COUNT(*) FROM outbox") as cur:
            row = await cur.fetchone()
        return int(row[0]) if row else 0

    async def ack(self, message_id: str) -> bool:
        async with self._lock:
            cur = await self._db.execute("DELETE FROM outbox WHERE id = ?", (message_id,))
            await self._db.commit()
        return cur.rowcount > 0

    # ----------------------------------------------------------------- commands

    async def command_result(self, command_id: str) -> CommandResult | None:
        async with self._db.execute(
            "SELECT result FROM commands WHERE command_id = ?", (command_id,)
        ) as cur:
            row = await cur.fetchone()
        return CommandResult.model_validate_json(row[0]) if row else None

    async def record_command(self, result: CommandResult) -> None:
        async with self._lock:
            await self._db.execute(
                "INSERT OR REPLACE INTO commands(command_id, result, at) VALUES (?, ?, ?)",
                (result.command_id, result.model_dump_json(), time.time()),
            )
            await self._db.execute(
                "DELETE FROM commands WHERE command_id NOT IN (SELECT command_id FROM commands ORDER BY at DESC LIMIT ?)",
                (KEEP_COMMANDS,),
            )
            await self._db.commit()

    async def applied_command_ids(self) -> list[str]:
        async with self._db.execute(
            "SELECT command_id FROM commands ORDER BY at DESC LIMIT ?", (KEEP_COMMANDS,)
        ) as cur:
            return [row[0] async for row in cur]

    # ----------------------------------------------------------------- mission state

    async def save_mission_state(self, data: dict[str, Any]) -> None:
        async with self._lock:
            await self._db.execute(
                "INSERT OR REPLACE INTO kv(key, value) VALUES ('mission_state', ?)",
                (json.dumps(data),),
            )
            await self._db.commit()

    async def load_mission_state(self) -> dict[str, Any] | None:
        raw = await self._get("mission_state")
        return json.loads(raw) if raw else None

    async def _get(self, key: str) -> str | None:
        async with self._db.execute("SELECT value FROM kv WHERE key = ?", (key,)) as cur:
            row = await cur.fetchone()
        return str(row[0]) if row else None
