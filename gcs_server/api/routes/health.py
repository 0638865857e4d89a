from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse
from pydantic import BaseModel

from ... import __version__
from ...services import health
from ..deps import SessionDep

router = APIRouter(tags=["health"])


class HealthOut(BaseModel):
    status: str
    version: str
    database: str


@router.get("/health", response_model=HealthOut, responses={503: {"model": HealthOut}})
async def get_health(session: SessionDep) -> JSONResponse:
    """Liveness and database reachability; 503 when the database does not answer."""
    ok = await health.database_ok(session)
    body = HealthOut(
        status="ok" if ok else "degraded",
        version=__version__,
        database="ok" if ok else "unreachable",
    )
    return JSONResponse(body.model_dump(), status_code=200 if ok else 503)
