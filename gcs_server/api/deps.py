"""Typed FastAPI dependencies: the runtime and its parts, a database session, the caller."""

from __future__ import annotations

from collections.abc import AsyncIterator
from typing import Annotated
from urllib.parse import urlsplit

from fastapi import Depends, Request
from sqlalchemy.ext.asyncio import AsyncSession
from starlette.requests import HTTPConnection

from skydrop_contracts.enums import Role

from ..config import Settings
from ..errors import Forbidden, Unauthorized
from ..models import User
from ..runtime import Runtime
from ..services import auth
from ..services.dispatch import CommandDispatcher

SESSION_COOKIE = "skydrop_session"
_UNSAFE_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})


def get_runtime(connection: HTTPConnection) -> Runtime:
    runtime: Runtime = connection.app.state.runtime
    return runtime


RuntimeDep = Annotated[Runtime, Depends(get_runtime)]


def get_settings(runtime: RuntimeDep) -> Settings:
    return runtime.settings


def get_dispatcher(runtime: RuntimeDep) -> CommandDispatcher:
    return runtime.dispatcher


SettingsDep = Annotated[Settings, Depends(get_settings)]
DispatcherDep = Annotated[CommandDispatcher, Depends(get_dispatcher)]


async def get_session(runtime: RuntimeDep) -> AsyncIterator[AsyncSession]:
    """One session per request; services commit, anything uncommitted is rolled back on exit."""
    async with runtime.sessions() as session:
        yield session


SessionDep = Annotated[AsyncSession, Depends(get_session)]


def session_token(connection: HTTPConnection) -> tuple[str, bool] | None:
    """The caller's session token and whether it came from the cookie (else the bearer header)."""
    header = connection.headers.get("authorization", "")
    scheme, _, credentials = header.partition(" ")
    if scheme.lower() == "bearer" and credentials.strip():
        return credentials.strip(), False
    cookie = connection.cookies.get(SESSION_COOKIE)
    return (cookie, True) if cookie else None


def _cross_origin(request: Request) -> bool:
    origin = request.headers.get("origin")
    if origin is None:
        return False
    return (
        origin == "null"
        or urlsplit(origin).netloc.lower() != request.headers.get("host", "").lower()
    )


async def current_user(request: Request, session: SessionDep) -> User:
    found = session_token(request)
    if found is None:
        raise Unauthorized(
            "log in first: POST /api/auth/login, then send the bearer token or the session cookie"
        )
    token, from_cookie = found
    user = await auth.user_for_token(session, token)
    if user is None:
        raise Unauthorized("the session has expired or was ended; log in again")
    if from_cookie and request.method in _UNSAFE_METHODS and _cross_origin(request):
        # The cookie is SameSite=Strict already; this also stops same-site, cross-origin pages.
        raise Forbidden("cross-origin request refused")
    request.state.session_token = token
    return user


UserDep = Annotated[User, Depends(current_user)]


def _role(*allowed: Role) -> object:
    async def check(user: UserDep) -> User:
        if user.role not in allowed:
            names = " or ".join(role.value for role in allowed)
            raise Forbidden(f"{user.role.value} accounts cannot do this; it needs {names}")
        return user

    return Depends(check)


OperatorDep = Annotated[User, _role(Role.ADMIN, Role.OPERATOR)]
AdminDep = Annotated[User, _role(Role.ADMIN)]
