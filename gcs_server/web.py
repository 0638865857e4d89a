"""The built browser UI (gcs_web/dist) at /, with single-page-app fallback to index.html."""

from __future__ import annotations

from pathlib import Path

from fastapi import FastAPI, HTTPException
from fastapi.responses import FileResponse

#: Paths the UI must never shadow: a typo under /api is a JSON 404, not the UI.
_RESERVED = ("api/", "api", "docs", "openapi.json", "redoc")


def mount_web(app: FastAPI, web_dir: Path) -> None:
    root = web_dir.resolve()
    index = root / "index.html"

    @app.get("/{path:path}", include_in_schema=False)
    async def web(path: str) -> FileResponse:
        if path.startswith(_RESERVED):
            raise HTTPException(404, f"no such endpoint: /{path}")
        if not index.is_file():
            raise HTTPException(404, f"the web UI is not built (no {index}); run `make web`")
        candidate = (root / path).resolve()
        if path and candidate.is_file() and candidate.is_relative_to(root):
            # Vite puts content hashes in asset names, so they can be cached for good.
            cache = (
                "public, max-age=31536000, immutable" if path.startswith("assets/") else "no-cache"
            )
            return FileResponse(candidate, headers={"Cache-Control": cache})
        return FileResponse(index, headers={"Cache-Control": "no-cache"})
