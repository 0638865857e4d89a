"""Operator accounts (admin only through the API; the CLI acts as ``system``)."""

from __future__ import annotations

from collections.abc import Sequence

from sqlalchemy import delete, func, select
from sqlalchemy.ext.asyncio import AsyncSession

from skydrop_contracts.enums import Role

from ..errors import Conflict, NotFound
from ..models import AuthSession, User
from ..schemas.users import UserCreate, UserUpdate
from ..security import PasswordHasher
from . import audit
from .audit import Actor
from .paging import paginate


async def find_by_username(session: AsyncSession, username: str) -> User | None:
    query = select(User).where(func.lower(User.username) == username.strip().lower())
    return (await session.scalars(query)).one_or_none()


async def get_user(session: AsyncSession, user_id: int) -> User:
    user = await session.get(User, user_id)
    if user is None:
        raise NotFound(f"user {user_id} does not exist")
    return user


async def list_users(session: AsyncSession, limit: int, offset: int) -> tuple[Sequence[User], int]:
    return await paginate(session, select(User).order_by(User.id), limit, offset)


async def create_user(
    session: AsyncSession, passwords: PasswordHasher, actor: Actor, data: UserCreate
) -> User:
    if await find_by_username(session, data.username) is not None:
        raise Conflict(f"the username {data.username!r} is taken")
    user = User(
        username=data.username,
        full_name=data.full_name,
        role=data.role,
        password_hash=passwords.hash(data.password),
    )
    session.add(user)
    await session.flush()
    audit.record(
        session, actor, "user.create", "user", user.id, username=user.username, role=user.role.value
    )
    await session.commit()
    return user


async def _other_active_admins(session: AsyncSession, user: User) -> int:
    query = select(func.count()).where(
        User.role == Role.ADMIN, User.disabled.is_(False), User.id != user.id
    )
    return (await session.execute(query)).scalar_one()


async def update_user(
    session: AsyncSession, passwords: PasswordHasher, actor: Actor, user_id: int, data: UserUpdate
) -> User:
    user = await get_user(session, user_id)
    loses_admin = (
        user.role is Role.ADMIN
        and not user.disabled
        and ((data.role is not None and data.role is not Role.ADMIN) or data.disabled is True)
    )
    if loses_admin and await _other_active_admins(session, user) == 0:
        raise Conflict(f"{user.username!r} is the last active admin; make another admin first")
    changed: list[str] = []
    if data.role is not None and data.role is not user.role:
        user.role = data.role
        changed.append("role")
    if data.full_name is not None and data.full_name != user.full_name:
        user.full_name = data.full_name
        changed.append("full_name")
    if data.disabled is not None and data.disabled != user.disabled:
        user.disabled = data.disabled
        changed.append("disabled")
    if data.password is not None:
        user.password_hash = passwords.hash(data.password)
        changed.append("password")
    if {"disabled", "password", "role"} & set(changed):
        # A disabled account, a reset password or a new role ends the user's open sessions.
        await session.execute(delete(AuthSession).where(AuthSession.user_id == user.id))
    audit.record(session, actor, "user.update", "user", user.id, changed=changed)
    await session.commit()
    return user


async def set_password(
    session: AsyncSession, passwords: PasswordHasher, actor: Actor, user: User, password: str
) -> None:
    """Used by the CLI and the demo: (re)set a password, keeping the user's other fields."""
    user.password_hash = passwords.hash(password)
    await session.execute(delete(AuthSession).where(AuthSession.user_id == user.id))
    audit.record(session, actor, "user.update", "user", user.id, changed=["password"])
    await session.commit()
