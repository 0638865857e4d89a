"""The built UI at / with single-page-app fallback, never shadowing the API."""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from pathlib import Path

from tests.support.gcs import Gcs
from tests.support.gcs_client import expect


async def test_spa_files_and_fallback(
    make_gcs: Callable[..., Awaitable[Gcs]], tmp_path: Path
) -> None:
    web = tmp_path / "dist"
    (web / "assets").mkdir(parents=True)
    (web / "index.html").write_text("<!doctype html><title>Skydrop</title>")
    (web / "assets" / "app-1234.js").write_text("console.log(1)")
    (tmp_path / "secret.txt").write_text("outside")
    gcs = await make_gcs(web_dir=web)
    root = await gcs.anon.get("/")
    assert root.status_code == 200 and "<title>Skydrop</title>" in root.text
    asset = await gcs.anon.get("/assets/app-1234.js")
    assert asset.text == "console.log(1)" and "immutable" in asset.headers["cache-control"]
    deep = await gcs.anon.get("/deliveries/42/replay")
    assert deep.status_code == 200 and "<title>Skydrop</title>" in deep.text
    escape = await gcs.anon.get("/..%2Fsecret.txt")
    assert "outside" not in escape.text
    assert expect(await gcs.anon.get("/api/deliveries/x/y/z"), 404)["detail"].startswith(
        "no such endpoint"
    )


async def test_without_a_build_the_root_explains(gcs: Gcs) -> None:
    assert "run `make web`" in expect(await gcs.anon.get("/"), 404)["detail"]
