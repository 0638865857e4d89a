"""The embedded hub: subscribers in this process only, no other service."""

from __future__ import annotations

from .base import Hub, HubMessage


class InProcessHub(Hub):
    async def start(self) -> None:
        return None

    async def aclose(self) -> None:
        self._by_topic.clear()

    async def _first_subscribed(self, topics: list[str]) -> None:
        return None

    async def _last_unsubscribed(self, topics: list[str]) -> None:
        return None

    async def publish(self, topic: str, payload: str) -> None:
        self._deliver_local(HubMessage(topic, payload))
