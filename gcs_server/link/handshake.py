"""Opening an agent link: token, hello, version, then the session until the socket closes.

Refusals are logged and told to the agent in an ``error`` message before the
close code of ``skydrop_contracts.link`` (4401 token, 4400 hello/version,
4408 no hello in time).
"""

from __future__ import annotations

import asyncio

import structlog
from pydantic import ValidationError

from skydrop_contracts.link import (
    CLOSE_HELLO_TIMEOUT,
    CLOSE_PROTOCOL,
    CLOSE_UNAUTHORIZED,
    HELLO_TIMEOUT_S,
    PROTOCOL_VERSION,
    Hello,
    LinkError,
    Welcome,
    encode,
    parse_agent_message,
)

from ..services import presence
from ..services.vehicles import authenticate_vehicle_token
from .messages import describe_error
from .service import AgentLink
from .session import AgentSession
from .transport import AgentSocket, Disconnected, ErrorCode

log = structlog.get_logger(__name__)


def bearer_token(authorization: str | None) -> str | None:
    scheme, _, token = (authorization or "").partition(" ")
    return token.strip() or None if scheme.lower() == "bearer" else None


async def _refuse(
    socket: AgentSocket, close_code: int, code: ErrorCode, message: str, **context: object
) -> None:
    log.warning("agent_link_refused", code=code, message=message, close_code=close_code, **context)
    try:
        await socket.send(encode(LinkError(code=code, message=message[:1000])))
        # A close reason is at most 123 bytes of UTF-8.
        await socket.close(close_code, message.encode()[:123].decode(errors="ignore"))
    except Disconnected:
        pass


async def _receive_hello(socket: AgentSocket, peer: str, vehicle_id: int) -> Hello | None:
    async def refuse(close_code: int, code: ErrorCode, message: str, **more: object) -> None:
        await _refuse(socket, close_code, code, message, peer=peer, vehicle_id=vehicle_id, **more)

    try:
        async with asyncio.timeout(HELLO_TIMEOUT_S):
            raw = await socket.receive()
    except TimeoutError:
        await refuse(CLOSE_HELLO_TIMEOUT, "bad_message", f"no hello within {HELLO_TIMEOUT_S:g} s")
        return None
    try:
        hello = parse_agent_message(raw)
    except (ValidationError, ValueError) as exc:
        await refuse(
            CLOSE_PROTOCOL,
            "bad_message",
            f"the first message must be a valid hello; {describe_error(exc)}",
        )
        return None
    if not isinstance(hello, Hello):
        await refuse(
            CLOSE_PROTOCOL, "bad_message", f"the first message must be hello, not {hello.type}"
        )
        return None
    if hello.protocol_version != PROTOCOL_VERSION:
        message = f"agent speaks link protocol {hello.protocol_version}, this GCS speaks {PROTOCOL_VERSION}"
        await refuse(CLOSE_PROTOCOL, "protocol_version", message, agent_version=hello.agent_version)
        return None
    return hello


async def serve_agent(
    link: AgentLink, socket: AgentSocket, authorization: str | None, peer: str
) -> None:
    """Run one agent connection from the handshake to its end; never raises for the agent's faults."""
    token = bearer_token(authorization)
    async with link.parts.sessions() as db:
        vehicle = await authenticate_vehicle_token(db, token) if token else None
        identity = (vehicle.id, vehicle.name, vehicle.token_hash) if vehicle else None
    if identity is None:
        why = (
            "wrong, rotated or disabled vehicle token"
            if token
            else "no vehicle token (Authorization: Bearer …)"
        )
        await _refuse(socket, CLOSE_UNAUTHORIZED, "unauthorized", why, peer=peer)
        return
    vehicle_id, vehicle_name, token_hash = identity
    hello = await _receive_hello(socket, peer, vehicle_id)
    if hello is None:
        return
    session = AgentSession(link.parts, socket, vehicle_id, token_hash, hello)
    await link.registry.attach(session)
    log.info("agent_connected", vehicle_id=vehicle_id, peer=peer, session=session.id[:8],
             agent_version=hello.agent_version, state=hello.state.value, delivery_id=hello.delivery_id)  # fmt: skip
    try:
        # Online in the database before the agent hears welcome: what it does next is seen as online.
        async with link.parts.sessions() as db:
            await presence.mark_connected(db, vehicle_id, hello.agent_version)
        await session.send(
            Welcome(
                protocol_version=PROTOCOL_VERSION, vehicle_id=vehicle_id, vehicle_name=vehicle_name
            )
        )
        await link.parts.publisher.presence(session.presence(session.last_heard_s))
        await session.send_pending()
        await session.run()
    except Disconnected:
        pass
    finally:
        await link.registry.detach(session)
        await link.monitor.disconnected(session)
        log.info(
            "agent_disconnected",
            vehicle_id=vehicle_id,
            session=session.id[:8],
            replaced=session.replaced,
        )
