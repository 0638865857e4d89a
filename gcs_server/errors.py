"""Domain errors raised by services; the API turns each into one HTTP status with its message."""

from __future__ import annotations

from typing import Any


class DomainError(Exception):
    status_code = 400

    def __init__(self, message: str, **detail: Any) -> None:
        super().__init__(message)
        self.message = message
        self.detail = detail


class NotFound(DomainError):
    status_code = 404


class Invalid(DomainError):
    """Well-formed input that breaks a rule (a route too long for the battery, an unknown parcel id)."""

    status_code = 422


class Conflict(DomainError):
    """The request clashes with the current state (a command the delivery's state does not allow)."""

    status_code = 409


class Unauthorized(DomainError):
    status_code = 401


class Forbidden(DomainError):
    status_code = 403


class TooManyRequests(DomainError):
    status_code = 429

    def __init__(self, message: str, retry_after_s: int) -> None:
        super().__init__(message, retry_after_s=retry_after_s)
        self.retry_after_s = retry_after_s
