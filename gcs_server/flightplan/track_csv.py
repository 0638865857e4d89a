"""A delivery's flown track as CSV, one row per stored sample, units in the column names."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence

from ..schemas.deliveries import TrackPointOut

COLUMNS = (
    ("time_utc", "ts"),
    ("lat_deg", "lat"),
    ("lon_deg", "lon"),
    ("alt_amsl_m", "alt_amsl"),
    ("alt_rel_m", "alt_rel"),
    ("speed_m_s", "speed_m_s"),
    ("heading_rad", "heading_rad"),
    ("battery_pct", "battery_pct"),
    ("battery_v", "battery_v"),
    ("flight_mode", "flight_mode"),
    ("agent_state", "agent_state"),
)


def track_csv(track: Sequence[TrackPointOut]) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow([header for header, _ in COLUMNS])
    for point in track:
        row = []
        for _, field in COLUMNS:
            value = getattr(point, field)
            row.append("" if value is None else value.isoformat() if field == "ts" else str(value))
        writer.writerow(row)
    return out.getvalue()
