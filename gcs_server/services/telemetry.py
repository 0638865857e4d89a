"""Thinned track storage: about one telemetry point per second per vehicle, plus one at every event.

Points are buffered and written in one statement per flush, so a hundred
vehicles cost one short transaction a second, not a hundred.
"""

from __future__ import annotations

import asyncio
import math
from dataclasses import dataclass

import structlog
from sqlalchemy import insert
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from skydrop_contracts.link import Telemetry

from ..models import TrackPoint

log = structlog.get_logger(__name__)

#: Points kept in memory while the database refuses writes, before the oldest are dropped.
_MAX_BUFFERED = 20_000


@dataclass(slots=True)
class _Latest:
    telemetry: Telemetry
    delivery_id: int
    stored_at_s: float | None  # monotonic time this sample was stored, None: not yet


class TrackRecorder:
    def __init__(
        self,
        sessions: async_sessionmaker[AsyncSession],
        interval_s: float = 1.0,
        flush_s: float = 1.0,
    ) -> None:
        self._sessions = sessions
        self._interval_s = interval_s
        self._flush_s = flush_s
        self._latest: dict[int, _Latest] = {}
        self._last_stored_s: dict[int, float] = {}
        self._rows: list[dict[str, object]] = []

    def offer(self, vehicle_id: int, delivery_id: int, telemetry: Telemetry, now_s: float) -> None:
        """A telemetry sample of an active delivery; kept if the last kept one is ``interval_s`` old."""
        latest = _Latest(telemetry, delivery_id, None)
        self._latest[vehicle_id] = latest
        last = self._last_stored_s.get(vehicle_id)
        if last is None or now_s - last >= self._interval_s:
            self._store(vehicle_id, latest, now_s)

    def at_event(self, vehicle_id: int, delivery_id: int, now_s: float) -> None:
        """An event happened: keep the vehicle's latest sample of that delivery, if not kept yet."""
        latest = self._latest.get(vehicle_id)
        if latest is not None and latest.stored_at_s is None and latest.delivery_id == delivery_id:
            self._store(vehicle_id, latest, now_s)

    def forget(self, vehicle_id: int) -> None:
        self._latest.pop(vehicle_id, None)

    async def run(self) -> None:
        """Flush every ``flush_s`` until cancelled (a last flush is the caller's ``flush``)."""
        while True:
            await asyncio.sleep(self._flush_s)
            await self.flush()

    async def flush(self) -> None:
        if not self._rows:
            return
        rows, self._rows = self._rows, []
        try:
            async with self._sessions() as session:
                await session.execute(insert(TrackPoint), rows)
                await session.commit()
        except SQLAlchemyError as exc:
            self._rows = (rows + self._rows)[-_MAX_BUFFERED:]
            log.warning("track_flush_failed", error=str(exc), buffered=len(self._rows))

    def _store(self, vehicle_id: int, latest: _Latest, now_s: float) -> None:
        t = latest.telemetry
        if t.lat_deg is None or t.lon_deg is None or t.alt_amsl_m is None:
            return  # no position fix: nothing to draw
        speed = (
            math.hypot(t.vel_n_m_s, t.vel_e_m_s)
            if t.vel_n_m_s is not None and t.vel_e_m_s is not None
            else None
        )
        self._rows.append(
            {
                "delivery_id": latest.delivery_id,
                "vehicle_id": vehicle_id,
                "ts": t.ts,
                "lat": t.lat_deg,
                "lon": t.lon_deg,
                "alt_amsl": t.alt_amsl_m,
                "alt_rel": t.alt_rel_m,
                "speed_m_s": speed,
                "heading_rad": t.heading_rad,
                "battery_pct": t.battery_pct,
                "battery_v": t.battery_v,
                "flight_mode": t.flight_mode,
                "agent_state": t.state,
            }
        )
        latest.stored_at_s = now_s
        self._last_stored_s[vehicle_id] = now_s
