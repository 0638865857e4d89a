"""WebSocket endpoints: the agent link (``AGENT_LINK_PATH``) and the browser live stream (``LIVE_PATH``).

Both accept the handshake first and then refuse with a close code and reason
(a browser cannot read an HTTP status of a refused WebSocket handshake).
"""

from __future__ import annotations

import asyncio
import contextlib
from typing import Any
from urllib.parse import urlsplit

import structlog
from fastapi import APIRouter, WebSocket
from pydantic import ValidationError
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker
from starlette.websockets import WebSocketDisconnect, WebSocketState

from skydrop_contracts.link import AGENT_LINK_PATH, MAX_MESSAGE_BYTES
from skydrop_contracts.live import (
    LIVE_CLOSE_TOO_SLOW,
    LIVE_CLOSE_UNAUTHORIZED,
    LIVE_PATH,
    LiveSubscribe,
)

from ..hub.live import LiveClient, LiveFanout, SlowClient
from ..link.handshake import serve_agent
from ..link.monitor import stored_presence
from ..link.service import AgentLink
from ..link.transport import Disconnected
from ..services import auth, presence
from .deps import get_runtime, session_token

log = structlog.get_logger(__name__)

router = APIRouter()

#: uvicorn's WebSocket options for the GCS (``skydrop-gcs serve``). No permessage-deflate:
#: compressing every live frame for every browser cost the GCS more CPU than the whole
#: fan-out, for loopback/LAN browsers and ~6 KB/s agents. Frames larger than a few
#: protocol maxima are cut off by uvicorn (close 1009) before they are buffered whole.
UVICORN_WS_OPTIONS: dict[str, Any] = {
    "ws_per_message_deflate": False,
    "ws_max_size": 4 * MAX_MESSAGE_BYTES,
}

#: How often a browser's login is checked again on an open live socket, s.
REVALIDATE_EVERY_S = 30.0
#: Close code for a live socket that sent something other than a ``subscribe`` message.
CLOSE_POLICY = 1008


class _AgentTransport:
    """``AgentSocket`` over a Starlette WebSocket."""

    def __init__(self, websocket: WebSocket) -> None:
        self._ws = websocket

    async def receive(self) -> str | bytes:
        message = await self._ws.receive()
        if message["type"] == "websocket.disconnect":
            raise Disconnected
        text = message.get("text")
        return text if text is not None else message.get("bytes") or b""

    async def send(self, text: str) -> None:
        try:
            await self._ws.send_text(text)
        except (WebSocketDisconnect, RuntimeError, OSError) as exc:
            raise Disconnected from exc

    async def close(self, code: int, reason: str) -> None:
        if self._ws.application_state is WebSocketState.CONNECTED:
            with contextlib.suppress(RuntimeError, OSError):
                await self._ws.close(code, reason)


def _link(websocket: WebSocket) -> AgentLink:
    link = get_runtime(websocket).link
    if link is None:
        raise RuntimeError("the agent link is not part of this runtime")
    return link


def _peer(websocket: WebSocket) -> str:
    client = websocket.client
    return f"{client.host}:{client.port}" if client else "unknown"


@router.websocket(AGENT_LINK_PATH)
async def agent_link(websocket: WebSocket) -> None:
    """The agent's link: ``Authorization: Bearer <vehicle token>``, then ``hello``."""
    link = _link(websocket)
    await websocket.accept()
    await serve_agent(
        link, _AgentTransport(websocket), websocket.headers.get("authorization"), _peer(websocket)
    )


# --------------------------------------------------------------------------- browsers


def _browser_token(websocket: WebSocket) -> str | None:
    """The login token of a browser socket: ``?token=``, the bearer header, or the session cookie.

    A cookie only counts on a same-origin socket, so another site's page cannot
    open the live stream with the operator's cookie.
    """
    token = websocket.query_params.get("token")
    if token:
        return token
    found = session_token(websocket)
    if found is None:
        return None
    token, from_cookie = found
    origin = websocket.headers.get("origin")
    if (
        from_cookie
        and origin
        and urlsplit(origin).netloc.lower() != websocket.headers.get("host", "").lower()
    ):
        return None
    return token


async def _logged_in(sessions: async_sessionmaker[AsyncSession], token: str | None) -> bool:
    if not token:
        return False
    async with sessions() as db:
        return await auth.user_for_token(db, token) is not None


@router.websocket(LIVE_PATH)
async def live(websocket: WebSocket) -> None:
    """The browser live stream (``skydrop_contracts.live``); ``?vehicle_id=`` (repeatable) filters it."""
    runtime = get_runtime(websocket)
    link = _link(websocket)
    await websocket.accept()
    token = _browser_token(websocket)
    if not await _logged_in(runtime.sessions, token):
        log.info("live_refused", peer=_peer(websocket))
        await websocket.close(LIVE_CLOSE_UNAUTHORIZED, "log in first: session cookie or ?token=")
        return
    raw_ids = websocket.query_params.getlist("vehicle_id")
    if not all(raw.isdigit() for raw in raw_ids):
        await websocket.close(CLOSE_POLICY, "vehicle_id must be a vehicle id (an integer)")
        return
    client = link.fanout.connect([int(raw) for raw in raw_ids] if raw_ids else None)
    try:
        await websocket.send_text("[" + await _state(link.fanout, runtime.sessions, client) + "]")
        code, reason = await _stream(websocket, client, runtime.sessions, token or "")
        if websocket.application_state is WebSocketState.CONNECTED:
            await websocket.close(code, reason)
    except (WebSocketDisconnect, RuntimeError, OSError):
        pass
    finally:
        link.fanout.disconnect(client)


async def _state(
    fanout: LiveFanout, sessions: async_sessionmaker[AsyncSession], client: LiveClient
) -> str:
    """The ``state`` message; vehicles no process reported yet come from the database."""
    async with sessions() as db:
        rows = await presence.all_presence(db)
    known = fanout.known_vehicles()
    fallback = {
        vehicle_id: stored_presence(vehicle_id, last_seen_at, status).model_dump_json()
        for vehicle_id, status, last_seen_at in rows
        if vehicle_id not in known
    }
    return fanout.state_message(client, fallback)


async def _stream(
    websocket: WebSocket, client: LiveClient, sessions: async_sessionmaker[AsyncSession], token: str
) -> tuple[int, str]:
    """Send frames, read ``subscribe`` messages and re-check the login; returns why it ended."""

    async def write() -> tuple[int, str]:
        while True:
            try:
                frame = await client.next_frame()
            except SlowClient as exc:
                log.warning("live_client_too_slow", peer=_peer(websocket), detail=str(exc))
                return LIVE_CLOSE_TOO_SLOW, "reading too slowly; reconnect"
            await websocket.send_text(frame)

    async def read() -> tuple[int, str]:
        while True:
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                return 1000, ""
            try:
                subscribe = LiveSubscribe.model_validate_json(
                    message.get("text") or message.get("bytes") or b""
                )
            except ValidationError as exc:
                return CLOSE_POLICY, f"expected a subscribe message: {exc.errors()[0]['msg']}"[:120]
            client.vehicle_ids = (
                None if subscribe.vehicle_ids is None else frozenset(subscribe.vehicle_ids)
            )

    async def revalidate() -> tuple[int, str]:
        while True:
            await asyncio.sleep(REVALIDATE_EVERY_S)
            if not await _logged_in(sessions, token):
                return LIVE_CLOSE_UNAUTHORIZED, "the session has ended; log in again"

    tasks = [asyncio.create_task(job()) for job in (write, read, revalidate)]
    try:
        done, _ = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
        return next(iter(done)).result()
    finally:
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)
