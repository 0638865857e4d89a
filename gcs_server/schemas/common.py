"""Field types and containers shared by the API schemas."""

from __future__ import annotations

import unicodedata
from typing import Annotated, Generic, TypeVar

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, StringConstraints

#: Database ids: positive and within a 32-bit signed column.
Id = Annotated[int, Field(ge=1, le=2**31 - 1)]


def _printable(value: str) -> str:
    # NUL is refused by PostgreSQL and control characters have no place in names or
    # addresses; refusing them here keeps both backends and every client consistent.
    for char in value:
        if unicodedata.category(char) in ("Cc", "Cs") and char not in "\n\t":
            raise ValueError(f"contains a control character (U+{ord(char):04X})")
    return value


_Printable = AfterValidator(_printable)
Name64 = Annotated[
    str, StringConstraints(strip_whitespace=True, min_length=1, max_length=64), _Printable
]
Name128 = Annotated[
    str, StringConstraints(strip_whitespace=True, min_length=1, max_length=128), _Printable
]
OptionalName128 = Annotated[
    str, StringConstraints(strip_whitespace=True, max_length=128), _Printable
]
Text500 = Annotated[str, StringConstraints(strip_whitespace=True, max_length=500), _Printable]
Address = Annotated[
    str, StringConstraints(strip_whitespace=True, min_length=1, max_length=500), _Printable
]
Phone = Annotated[
    str, StringConstraints(strip_whitespace=True, pattern=r"^\+?[0-9][0-9 ()./-]{2,30}$")
]
OptionalPhone = Annotated[
    str, StringConstraints(strip_whitespace=True, pattern=r"^(\+?[0-9][0-9 ()./-]{2,30})?$")
]
SearchText = Annotated[str, StringConstraints(strip_whitespace=True, max_length=100), _Printable]
Username = Annotated[
    str, StringConstraints(strip_whitespace=True, pattern=r"^[A-Za-z0-9_.@-]{1,64}$")
]
Password = Annotated[str, StringConstraints(min_length=8, max_length=256), _Printable]


class ApiModel(BaseModel):
    """Base of every request body: unknown fields and NaN/infinity are errors, not ignored."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class OutModel(BaseModel):
    model_config = ConfigDict(from_attributes=True)


T = TypeVar("T")


class Page(BaseModel, Generic[T]):
    items: list[T]
    total: int = Field(description="matching rows in all pages")
    limit: int
    offset: int


class ErrorOut(BaseModel):
    """Every 4xx answer: a human-readable message, plus specifics where they help."""

    detail: str
    errors: list[dict[str, object]] | None = None
