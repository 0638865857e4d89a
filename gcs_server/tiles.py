"""Raster map tiles from a local MBTiles file (https://github.com/mapbox/mbtiles-spec, 1.3).

An MBTiles file is SQLite: ``metadata(name, value)`` and ``tiles(zoom_level,
tile_column, tile_row, tile_data)`` with rows counted from the south (TMS), so
the XYZ ``y`` the map asks for is flipped. The file is opened read-only once
and shared; lookups run in a worker thread, one at a time.
"""

from __future__ import annotations

import asyncio
import sqlite3
import threading
from dataclasses import dataclass
from pathlib import Path

MEDIA_TYPES = {"png": "image/png", "jpg": "image/jpeg", "jpeg": "image/jpeg", "webp": "image/webp"}


class TileSourceError(ValueError):
    """An MBTiles file the GCS cannot serve; the message says which and why."""


@dataclass(frozen=True, slots=True)
class TileInfo:
    attribution: str
    media_type: str
    min_zoom: int
    max_zoom: int


class MBTiles:
    def __init__(self, path: Path) -> None:
        if not path.is_file():
            raise TileSourceError(f"map_mbtiles_path {path}: no such file")
        try:
            self._db = sqlite3.connect(
                f"file:{path.resolve().as_posix()}?mode=ro", uri=True, check_same_thread=False
            )
            metadata = dict(self._db.execute("SELECT name, value FROM metadata").fetchall())
            zooms = self._db.execute(
                "SELECT MIN(zoom_level), MAX(zoom_level) FROM tiles"
            ).fetchone()
        except sqlite3.DatabaseError as exc:
            raise TileSourceError(f"map_mbtiles_path {path}: not an MBTiles file ({exc})") from None
        tile_format = str(metadata.get("format", "")).lower()
        if tile_format not in MEDIA_TYPES:
            self._db.close()
            raise TileSourceError(
                f"map_mbtiles_path {path}: tile format {tile_format or '(none)'!r} is not a "
                f"raster format the map shows ({', '.join(MEDIA_TYPES)})"
            )
        self.info = TileInfo(
            attribution=str(metadata.get("attribution", "")),
            media_type=MEDIA_TYPES[tile_format],
            min_zoom=int(metadata.get("minzoom", zooms[0] if zooms[0] is not None else 0)),
            max_zoom=int(metadata.get("maxzoom", zooms[1] if zooms[1] is not None else 0)),
        )
        self._lock = threading.Lock()

    def _read(self, z: int, x: int, y: int) -> bytes | None:
        with self._lock:
            row = self._db.execute(
                "SELECT tile_data FROM tiles WHERE zoom_level = ? AND tile_column = ? AND tile_row = ?",
                (z, x, (1 << z) - 1 - y),
            ).fetchone()
        return None if row is None else bytes(row[0])

    async def tile(self, z: int, x: int, y: int) -> bytes | None:
        """The XYZ tile's image, or None where the file has none."""
        if not (0 <= x < 1 << z and 0 <= y < 1 << z):
            return None
        return await asyncio.to_thread(self._read, z, x, y)

    def close(self) -> None:
        self._db.close()
