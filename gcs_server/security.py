"""Secrets: argon2id password hashes, login session tokens and vehicle (agent) tokens."""

from __future__ import annotations

import hashlib
import hmac
import secrets

from argon2 import PasswordHasher as Argon2Hasher
from argon2.exceptions import InvalidHashError, VerificationError

from .config import Settings


class PasswordHasher:
    """argon2id with the cost from the settings; verifies in constant time per hash."""

    def __init__(self, settings: Settings) -> None:
        self._argon2 = Argon2Hasher(
            time_cost=settings.argon2_time_cost, memory_cost=settings.argon2_memory_kib
        )
        # Verifying against this when the user does not exist keeps the timing of
        # "unknown user" and "wrong password" alike.
        self._dummy_hash = self._argon2.hash(secrets.token_urlsafe(16))

    def hash(self, password: str) -> str:
        return self._argon2.hash(password)

    def verify(self, password_hash: str | None, password: str) -> bool:
        try:
            self._argon2.verify(password_hash or self._dummy_hash, password)
        except (VerificationError, InvalidHashError):
            return False
        return password_hash is not None

    def needs_rehash(self, password_hash: str) -> bool:
        return self._argon2.check_needs_rehash(password_hash)


def new_secret() -> str:
    """256 random bits, URL-safe."""
    return secrets.token_urlsafe(32)


def hash_secret(secret: str) -> str:
    """SHA-256 hex of a high-entropy random secret (a slow hash adds nothing for 256-bit secrets)."""
    return hashlib.sha256(secret.encode()).hexdigest()


def vehicle_token(vehicle_id: int, secret: str) -> str:
    """The agent token: ``<vehicle id>.<secret>``, so the vehicle is found without a scan."""
    return f"{vehicle_id}.{secret}"


def split_vehicle_token(token: str) -> tuple[int, str] | None:
    vehicle_id, dot, secret = token.partition(".")
    if (
        not dot
        or not (vehicle_id.isascii() and vehicle_id.isdigit())
        or len(vehicle_id) > 9
        or not secret
    ):
        return None
    return int(vehicle_id), secret


def secret_matches(secret: str, stored_hash: str) -> bool:
    return hmac.compare_digest(hash_secret(secret), stored_hash)
