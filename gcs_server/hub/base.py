"""The hub interface: topics carry text payloads from publishers to subscribers.

Delivery is at most once and best effort: a subscriber whose queue is full
loses the message (counted in ``Subscription.dropped``). What must not be lost
lives in the database; the hub only carries news of it. Messages published on
one topic by one task arrive in that order.
"""

from __future__ import annotations

import asyncio
from abc import ABC, abstractmethod
from collections.abc import Iterable
from dataclasses import dataclass
from types import TracebackType

import structlog

log = structlog.get_logger(__name__)


class HubError(RuntimeError):
    """The hub could not carry a message (e.g. Redis is unreachable)."""


@dataclass(frozen=True, slots=True)
class HubMessage:
    topic: str
    payload: str


class Subscription:
    """The messages of some topics, received in order; use ``async with`` or ``aclose``."""

    def __init__(self, hub: Hub, topics: frozenset[str], maxsize: int) -> None:
        self.topics = topics
        self.dropped = 0
        self._hub = hub
        self._queue: asyncio.Queue[HubMessage] = asyncio.Queue(maxsize)
        self._closed = False

    def deliver(self, message: HubMessage) -> None:
        try:
            self._queue.put_nowait(message)
        except asyncio.QueueFull:
            self.dropped += 1
            if self.dropped == 1 or self.dropped % 1000 == 0:
                log.warning(
                    "hub_subscriber_overflow", topics=sorted(self.topics), dropped=self.dropped
                )

    async def get(self) -> HubMessage:
        return await self._queue.get()

    def get_nowait(self) -> HubMessage | None:
        try:
            return self._queue.get_nowait()
        except asyncio.QueueEmpty:
            return None

    def __aiter__(self) -> Subscription:
        return self

    async def __anext__(self) -> HubMessage:
        return await self.get()

    async def aclose(self) -> None:
        if not self._closed:
            self._closed = True
            await self._hub._unsubscribe(self)

    async def __aenter__(self) -> Subscription:
        return self

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        await self.aclose()


class Hub(ABC):
    """Topic fan-out. Subclasses carry published messages to ``_deliver_local`` of every process."""

    def __init__(self) -> None:
        self._by_topic: dict[str, set[Subscription]] = {}

    @abstractmethod
    async def start(self) -> None: ...

    @abstractmethod
    async def aclose(self) -> None: ...

    @abstractmethod
    async def publish(self, topic: str, payload: str) -> None:
        """Send ``payload`` to every subscriber of ``topic``; raises ``HubError`` if it cannot."""

    async def subscribe(self, topics: Iterable[str], maxsize: int = 10_000) -> Subscription:
        """Subscribe to ``topics``; messages published after this returns are received."""
        subscription = Subscription(self, frozenset(topics), maxsize)
        new_topics = [topic for topic in subscription.topics if topic not in self._by_topic]
        for topic in subscription.topics:
            self._by_topic.setdefault(topic, set()).add(subscription)
        if new_topics:
            try:
                await self._first_subscribed(new_topics)
            except BaseException:
                await self._unsubscribe(subscription)
                raise
        return subscription

    def has_subscribers(self, topic: str) -> bool:
        return topic in self._by_topic

    @abstractmethod
    async def _first_subscribed(self, topics: list[str]) -> None:
        """Hook: this process now has subscribers of ``topics``."""

    @abstractmethod
    async def _last_unsubscribed(self, topics: list[str]) -> None:
        """Hook: this process has no subscriber of ``topics`` any more."""

    def _deliver_local(self, message: HubMessage) -> None:
        for subscription in self._by_topic.get(message.topic, ()):
            subscription.deliver(message)

    async def _unsubscribe(self, subscription: Subscription) -> None:
        gone: list[str] = []
        for topic in subscription.topics:
            subscribers = self._by_topic.get(topic)
            if subscribers is None:
                continue
            subscribers.discard(subscription)
            if not subscribers:
                del self._by_topic[topic]
                gone.append(topic)
        if gone:
            await self._last_unsubscribed(gone)
