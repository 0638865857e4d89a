"""Login throttling: sliding windows of failed attempts per (username, client) and per client."""

from __future__ import annotations

import math
import time
from collections import OrderedDict, deque
from collections.abc import Callable

#: A client may fail this many times more often than one (username, client) pair,
#: so guessing across many usernames is slowed down too.
CLIENT_FACTOR = 4

_Key = tuple[str, str]


class LoginThrottle:
    """After ``max_failures`` failed logins within ``window_s`` further attempts wait.

    Keyed by username *and* client address, so an attacker elsewhere cannot lock
    a real operator out, and by client address alone with a larger allowance.
    Held in memory per process (it lives in the Runtime); the key table is
    bounded so a flood of names cannot grow it.
    """

    def __init__(
        self,
        max_failures: int,
        window_s: float,
        *,
        max_keys: int = 10_000,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._max_failures = max_failures
        self._window_s = window_s
        self._max_keys = max_keys
        self._clock = clock
        self._failures: OrderedDict[_Key, deque[float]] = OrderedDict()

    @staticmethod
    def _keys(username: str, client: str) -> tuple[_Key, _Key]:
        return (username.strip().lower(), client), ("", client)

    def _recent(self, key: _Key) -> deque[float]:
        failures = self._failures.get(key)
        if failures is None:
            return deque()
        horizon = self._clock() - self._window_s
        while failures and failures[0] <= horizon:
            failures.popleft()
        if not failures:
            del self._failures[key]
        return failures

    def _wait_s(self, key: _Key, limit: int) -> int:
        failures = self._recent(key)
        if len(failures) < limit:
            return 0
        return max(1, math.ceil(failures[-limit] + self._window_s - self._clock()))

    def retry_after_s(self, username: str, client: str) -> int:
        """Seconds until the next attempt is allowed; 0 when it is allowed now."""
        user_key, client_key = self._keys(username, client)
        return max(
            self._wait_s(user_key, self._max_failures),
            self._wait_s(client_key, self._max_failures * CLIENT_FACTOR),
        )

    def record_failure(self, username: str, client: str) -> None:
        now = self._clock()
        for key in self._keys(username, client):
            failures = self._recent(key)
            failures.append(now)
            self._failures[key] = failures
            self._failures.move_to_end(key)
        while len(self._failures) > self._max_keys:
            self._failures.popitem(last=False)

    def clear(self, username: str, client: str) -> None:
        """A successful login forgets that user's failures from this client."""
        self._failures.pop(self._keys(username, client)[0], None)
