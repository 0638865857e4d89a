from __future__ import annotations

from fastapi import APIRouter, status

from ...schemas.common import Page
from ...schemas.users import UserCreate, UserOut, UserUpdate
from ...services import users
from ...services.audit import Actor
from ..deps import AdminDep, RuntimeDep, SessionDep
from .params import ERRORS, PageDep, PathId

router = APIRouter(prefix="/users", tags=["users"], responses=ERRORS)


@router.get("", response_model=Page[UserOut])
async def list_users(_admin: AdminDep, session: SessionDep, page: PageDep) -> Page[UserOut]:
    rows, total = await users.list_users(session, page.limit, page.offset)
    return Page(
        items=[UserOut.model_validate(u) for u in rows],
        total=total,
        limit=page.limit,
        offset=page.offset,
    )


@router.post("", response_model=UserOut, status_code=status.HTTP_201_CREATED)
async def create_user(
    body: UserCreate, admin: AdminDep, runtime: RuntimeDep, session: SessionDep
) -> UserOut:
    user = await users.create_user(session, runtime.passwords, Actor.of(admin), body)
    return UserOut.model_validate(user)


@router.get("/{user_id}", response_model=UserOut)
async def get_user(user_id: PathId, _admin: AdminDep, session: SessionDep) -> UserOut:
    return UserOut.model_validate(await users.get_user(session, user_id))


@router.patch("/{user_id}", response_model=UserOut)
async def update_user(
    user_id: PathId, body: UserUpdate, admin: AdminDep, runtime: RuntimeDep, session: SessionDep
) -> UserOut:
    """Change role, name, password or disable; the last active admin cannot be demoted or disabled."""
    user = await users.update_user(session, runtime.passwords, Actor.of(admin), user_id, body)
    return UserOut.model_validate(user)
