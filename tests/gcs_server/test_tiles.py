"""The base map from a local MBTiles file: tiles at the UI's XYZ URL, attribution from the metadata."""

from __future__ import annotations

import sqlite3
from collections.abc import Awaitable, Callable
from pathlib import Path

import cv2
import numpy as np
import pytest

from gcs_server.tiles import MBTiles, TileSourceError
from tests.support.gcs import Gcs
from tests.support.gcs_client import expect


def png(value: int) -> bytes:
    ok, encoded = cv2.imencode(".png", np.full((256, 256, 3), value, np.uint8))
    assert ok
    return encoded.tobytes()


def make_mbtiles(path: Path, tile_format: str = "png") -> Path:
    """Zoom 1, the four tiles of the world, each a different grey; rows counted from the south."""
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE metadata (name TEXT, value TEXT)")
        db.execute(
            "CREATE TABLE tiles (zoom_level INTEGER, tile_column INTEGER, tile_row INTEGER, tile_data BLOB)"
        )
        metadata = {
            "name": "test area",
            "format": tile_format,
            "minzoom": "1",
            "maxzoom": "1",
            "attribution": "© OpenStreetMap contributors",
        }
        db.executemany("INSERT INTO metadata VALUES (?, ?)", metadata.items())
        for x in range(2):
            for tms_row in range(2):
                db.execute(
                    "INSERT INTO tiles VALUES (1, ?, ?, ?)", (x, tms_row, png(10 * x + tms_row))
                )
    return path


async def test_tiles_come_from_the_file_at_the_configured_url(
    make_gcs: Callable[..., Awaitable[Gcs]], tmp_path: Path
) -> None:
    gcs = await make_gcs(map_mbtiles_path=make_mbtiles(tmp_path / "area.mbtiles"))
    config = expect(await gcs.anon.get("/api/config"), 200)
    assert config["map_tile_url"] == "/api/tiles/{z}/{x}/{y}"
    assert config["map_attribution"] == "© OpenStreetMap contributors"
    assert config["map_max_native_zoom"] == 1
    # XYZ y=0 is the northern row: TMS row 1.
    north_west = await gcs.viewer.get("/api/tiles/1/0/0")
    assert north_west.status_code == 200 and north_west.headers["content-type"] == "image/png"
    assert north_west.content == png(1)
    assert (await gcs.viewer.get("/api/tiles/1/1/1")).content == png(10)
    missing = expect(await gcs.viewer.get("/api/tiles/2/0/0"), 404)
    assert missing["detail"] == "the base map has no tile 2/0/0"
    assert (await gcs.viewer.get("/api/tiles/1/2/0")).status_code == 404
    assert (await gcs.anon.get("/api/tiles/1/0/0")).status_code == 401


async def test_without_a_file_the_tile_url_setting_is_used(gcs: Gcs) -> None:
    config = expect(await gcs.anon.get("/api/config"), 200)
    assert config["map_tile_url"] == "" and config["map_attribution"] == ""
    assert expect(await gcs.viewer.get("/api/tiles/1/0/0"), 404)["detail"].startswith(
        "no base map file is configured"
    )


def test_a_file_the_map_cannot_show_is_refused_with_the_reason(tmp_path: Path) -> None:
    with pytest.raises(TileSourceError, match="tile format 'pbf' is not a raster format"):
        MBTiles(make_mbtiles(tmp_path / "vector.mbtiles", tile_format="pbf"))
    with pytest.raises(TileSourceError, match="no such file"):
        MBTiles(tmp_path / "absent.mbtiles")
    (tmp_path / "text.mbtiles").write_text("not sqlite")
    with pytest.raises(TileSourceError, match="not an MBTiles file"):
        MBTiles(tmp_path / "text.mbtiles")
