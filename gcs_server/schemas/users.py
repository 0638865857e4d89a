from __future__ import annotations

from datetime import datetime

from skydrop_contracts.enums import Role

from .common import ApiModel, OptionalName128, OutModel, Password, Username


class UserCreate(ApiModel):
    username: Username
    password: Password
    role: Role
    full_name: OptionalName128 = ""


class UserUpdate(ApiModel):
    """Only the fields given change."""

    role: Role | None = None
    disabled: bool | None = None
    password: Password | None = None
    full_name: OptionalName128 | None = None


class UserOut(OutModel):
    id: int
    username: str
    full_name: str
    role: Role
    disabled: bool
    created_at: datetime
