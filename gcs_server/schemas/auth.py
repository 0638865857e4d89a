from __future__ import annotations

from datetime import datetime
from typing import Annotated

from pydantic import Field, StringConstraints

from .common import ApiModel, Name64, Password
from .users import UserOut


class LoginRequest(ApiModel):
    username: Name64
    password: Annotated[str, StringConstraints(min_length=1, max_length=256)]


class LoginOut(ApiModel):
    access_token: str = Field(
        description="send as `Authorization: Bearer <token>`; the browser gets the same in a cookie"
    )
    token_type: str = "bearer"
    expires_at: datetime
    user: UserOut


class PasswordChange(ApiModel):
    current_password: Annotated[str, StringConstraints(min_length=1, max_length=256)]
    new_password: Password
