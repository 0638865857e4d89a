"""Logins: password check with throttling, sessions shared by the bearer token and the cookie."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime, timedelta

from sqlalchemy import delete, select
from sqlalchemy.ext.asyncio import AsyncSession

from ..errors import Forbidden, TooManyRequests, Unauthorized
from ..models import AuthSession, User, utc_now
from ..security import PasswordHasher, hash_secret, new_secret
from ..throttle import LoginThrottle
from . import audit
from .audit import Actor
from .users import find_by_username


@dataclass(frozen=True, slots=True)
class Login:
    token: str
    expires_at: datetime
    user: User


async def login(
    session: AsyncSession,
    passwords: PasswordHasher,
    throttle: LoginThrottle,
    *,
    username: str,
    password: str,
    client: str,
    ttl_s: int,
) -> Login:
    wait_s = throttle.retry_after_s(username, client)
    if wait_s:
        raise TooManyRequests(
            f"too many failed logins; try again in {wait_s} s", retry_after_s=wait_s
        )
    user = await find_by_username(session, username)
    if not passwords.verify(user.password_hash if user else None, password) or user is None:
        throttle.record_failure(username, client)
        audit.record(
            session,
            Actor(name=username[:80]),
            "auth.login_failed",
            "user",
            user.id if user else None,
            client=client,
        )
        await session.commit()
        raise Unauthorized("wrong username or password")
    if user.disabled:
        raise Forbidden(f"the account {user.username!r} is disabled")
    throttle.clear(username, client)
    if passwords.needs_rehash(user.password_hash):
        user.password_hash = passwords.hash(password)
    now = utc_now()
    await session.execute(
        delete(AuthSession).where(AuthSession.user_id == user.id, AuthSession.expires_at <= now)
    )
    token = new_secret()
    expires_at = now + timedelta(seconds=ttl_s)
    session.add(AuthSession(token_hash=hash_secret(token), user_id=user.id, expires_at=expires_at))
    audit.record(session, Actor.of(user), "auth.login", "user", user.id, client=client)
    await session.commit()
    return Login(token=token, expires_at=expires_at, user=user)


async def user_for_token(session: AsyncSession, token: str) -> User | None:
    """The active user of a session token, or None if it is unknown, expired or the user is disabled."""
    query = select(AuthSession).where(AuthSession.token_hash == hash_secret(token))
    found = (await session.scalars(query)).one_or_none()
    if found is None or found.expires_at <= utc_now() or found.user.disabled:
        return None
    return found.user


async def logout(session: AsyncSession, user: User, token: str) -> None:
    await session.execute(delete(AuthSession).where(AuthSession.token_hash == hash_secret(token)))
    audit.record(session, Actor.of(user), "auth.logout", "user", user.id)
    await session.commit()


async def change_own_password(
    session: AsyncSession,
    passwords: PasswordHasher,
    user: User,
    current: str,
    new: str,
    keep_token: str,
) -> None:
    """Change the caller's password; every other session of theirs ends."""
    if not passwords.verify(user.password_hash, current):
        raise Forbidden("the current password is wrong")
    user.password_hash = passwords.hash(new)
    await session.execute(
        delete(AuthSession).where(
            AuthSession.user_id == user.id, AuthSession.token_hash != hash_secret(keep_token)
        )
    )
    audit.record(session, Actor.of(user), "user.update", "user", user.id, changed=["password"])
    await session.commit()
