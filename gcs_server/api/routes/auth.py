from __future__ import annotations

from fastapi import APIRouter, Request, Response, status

from ...schemas.auth import LoginOut, LoginRequest, PasswordChange
from ...schemas.users import UserOut
from ...services import auth
from ..deps import SESSION_COOKIE, RuntimeDep, SessionDep, UserDep
from .params import ERRORS

router = APIRouter(prefix="/auth", tags=["auth"], responses=ERRORS)


def _client(request: Request) -> str:
    return request.client.host if request.client else "unknown"


@router.post("/login", response_model=LoginOut)
async def login(
    body: LoginRequest,
    request: Request,
    response: Response,
    runtime: RuntimeDep,
    session: SessionDep,
) -> LoginOut:
    """Check the password; answer a bearer token and set the same as an HttpOnly session cookie.

    Failed attempts are counted per username and client: past the limit the
    answer is 429 with ``Retry-After``.
    """
    settings = runtime.settings
    done = await auth.login(
        session,
        runtime.passwords,
        runtime.login_throttle,
        username=body.username,
        password=body.password,
        client=_client(request),
        ttl_s=settings.session_ttl_s,
    )
    response.set_cookie(
        SESSION_COOKIE,
        done.token,
        max_age=settings.session_ttl_s,
        path="/",
        httponly=True,
        secure=settings.cookie_secure,
        samesite="strict",
    )
    return LoginOut(
        access_token=done.token, expires_at=done.expires_at, user=UserOut.model_validate(done.user)
    )


@router.post("/logout", status_code=status.HTTP_204_NO_CONTENT)
async def logout(request: Request, response: Response, user: UserDep, session: SessionDep) -> None:
    """End this session (the token and the cookie stop working)."""
    await auth.logout(session, user, request.state.session_token)
    response.delete_cookie(SESSION_COOKIE, path="/", httponly=True, samesite="strict")


@router.get("/me", response_model=UserOut)
async def me(user: UserDep) -> UserOut:
    return UserOut.model_validate(user)


@router.post("/password", status_code=status.HTTP_204_NO_CONTENT)
async def change_password(
    body: PasswordChange, request: Request, user: UserDep, runtime: RuntimeDep, session: SessionDep
) -> None:
    """Change your own password; your other sessions end."""
    await auth.change_own_password(
        session,
        runtime.passwords,
        user,
        body.current_password,
        body.new_password,
        request.state.session_token,
    )
