"""The shared hub: Redis pub/sub, so several GCS processes see the same topics.

Each process keeps one subscriber connection (its local subscribers share it)
and one writer task that sends whatever queued up meanwhile in one round trip,
the payloads of each channel bundled in one Redis message (a JSON array of
strings): a burst of telemetry costs one Redis message per channel, not one
per telemetry message, on both the publishing and the subscribing side. The
subscriber connection also subscribes to a channel of its own so it stays
subscribed while no local subscriber exists; redis-py re-subscribes after a
reconnect. Messages published while Redis is down are lost (see base.py).
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import time
import uuid
from collections.abc import Iterable

import redis.asyncio as aioredis
import structlog
from redis.exceptions import RedisError

from .base import Hub, HubError, HubMessage, Subscription

log = structlog.get_logger(__name__)

_CLOSE_TIMEOUT_S = 5.0
_SUBSCRIBE_TIMEOUT_S = 5.0
_RETRY_S = (0.2, 0.5, 1.0, 2.0, 5.0)
_MAX_BATCH = 500
_MIN_WRITE_INTERVAL_S = 0.005


class RedisHub(Hub):
    def __init__(self, url: str, prefix: str = "skydrop:", max_queued: int = 20_000) -> None:
        super().__init__()
        self._url = url
        self._prefix = prefix
        self._outbox: asyncio.Queue[tuple[str, str]] = asyncio.Queue(max_queued)
        self._confirmed: dict[str, asyncio.Future[None]] = {}
        self._redis: aioredis.Redis | None = None
        self._pubsub: aioredis.client.PubSub | None = None
        self._tasks: list[asyncio.Task[None]] = []
        self._writer_failing = False
        self._lost = 0

    async def start(self) -> None:
        self._redis = aioredis.from_url(self._url, decode_responses=True)
        try:
            await self._redis.ping()
        except (RedisError, OSError) as exc:
            await self._redis.aclose()
            raise HubError(f"Redis at {self._url} is unreachable: {exc}") from exc
        self._pubsub = self._redis.pubsub()
        own = f"{self._prefix}process.{uuid.uuid4().hex}"
        confirmed = self._confirmed[own] = asyncio.get_running_loop().create_future()
        await self._pubsub.subscribe(own)
        self._tasks = [
            asyncio.create_task(self._read(), name="redis-hub-reader"),
            asyncio.create_task(self._write(), name="redis-hub-writer"),
        ]
        async with asyncio.timeout(_SUBSCRIBE_TIMEOUT_S):
            await confirmed
        del self._confirmed[own]
        log.info("redis_hub_started", url=self._url, prefix=self._prefix)

    async def aclose(self) -> None:
        for task in self._tasks:
            task.cancel()
        # Bounded: once in CI a closing hub waited for ever (no timer left in the loop) on a
        # reader inside redis-py's blocking get_message; a shutdown must not hang on it.
        with contextlib.suppress(TimeoutError, RedisError, OSError):
            async with asyncio.timeout(_CLOSE_TIMEOUT_S):
                await asyncio.gather(*self._tasks, return_exceptions=True)
                if self._pubsub is not None:
                    await self._pubsub.aclose()
                if self._redis is not None:
                    await self._redis.aclose()
        self._tasks = []
        self._by_topic.clear()

    async def publish(self, topic: str, payload: str) -> None:
        if not self._tasks:
            raise HubError("the Redis hub is not started")
        if self._writer_failing:
            raise HubError("Redis is unreachable")
        try:
            self._outbox.put_nowait((self._prefix + topic, payload))
        except asyncio.QueueFull as exc:
            raise HubError("the Redis hub's publish queue is full") from exc

    async def subscribe(self, topics: Iterable[str], maxsize: int = 10_000) -> Subscription:
        subscription = await super().subscribe(topics, maxsize)
        waits = [self._confirmed[self._prefix + t] for t in subscription.topics]
        try:
            async with asyncio.timeout(_SUBSCRIBE_TIMEOUT_S):
                await asyncio.gather(*waits)
        except (TimeoutError, RedisError, OSError) as exc:
            await subscription.aclose()
            raise HubError(f"Redis did not confirm the subscription to {sorted(topics)}") from exc
        return subscription

    async def _first_subscribed(self, topics: list[str]) -> None:
        assert self._pubsub is not None, "start() the hub first"
        loop = asyncio.get_running_loop()
        channels = [self._prefix + t for t in topics]
        for channel in channels:
            self._confirmed[channel] = loop.create_future()
        try:
            await self._pubsub.subscribe(*channels)
        except (RedisError, OSError) as exc:
            raise HubError(f"cannot subscribe to {topics}: {exc}") from exc

    async def _last_unsubscribed(self, topics: list[str]) -> None:
        assert self._pubsub is not None
        channels = [self._prefix + t for t in topics]
        for channel in channels:
            future = self._confirmed.pop(channel, None)
            if future is not None and not future.done():
                future.cancel()
        try:
            await self._pubsub.unsubscribe(*channels)
        except (RedisError, OSError) as exc:
            log.warning("redis_hub_unsubscribe_failed", topics=topics, error=str(exc))

    async def _read(self) -> None:
        assert self._pubsub is not None
        failures = 0
        while True:
            try:
                message = await self._pubsub.get_message(timeout=None)
            except (RedisError, OSError) as exc:
                delay = _RETRY_S[min(failures, len(_RETRY_S) - 1)]
                failures += 1
                log.warning("redis_hub_read_failed", error=str(exc), retry_in_s=delay)
                await asyncio.sleep(delay)
                continue
            failures = 0
            if message is None:
                continue
            kind, channel = message["type"], message["channel"]
            if kind == "message":
                topic = channel[len(self._prefix) :]
                try:
                    payloads = json.loads(message["data"])
                except ValueError:
                    log.error("redis_hub_bundle_malformed", channel=channel)
                    continue
                for payload in payloads:
                    self._deliver_local(HubMessage(topic, payload))
            elif kind == "subscribe":
                future = self._confirmed.get(channel)
                if future is not None and not future.done():
                    future.set_result(None)

    async def _write(self) -> None:
        assert self._redis is not None
        written_s = 0.0
        while True:
            batch = [await self._outbox.get()]
            # At most one round trip per _MIN_WRITE_INTERVAL_S: each costs ~0.1 ms of CPU in
            # redis-py, so a steady stream is bundled; after a quiet spell it goes at once.
            wait_s = written_s + _MIN_WRITE_INTERVAL_S - time.monotonic()
            if wait_s > 0:
                await asyncio.sleep(wait_s)
            written_s = time.monotonic()
            while len(batch) < _MAX_BATCH and not self._outbox.empty():
                batch.append(self._outbox.get_nowait())
            bundles: dict[str, list[str]] = {}
            for channel, payload in batch:
                bundles.setdefault(channel, []).append(payload)
            try:
                async with self._redis.pipeline(transaction=False) as pipe:
                    for channel, payloads in bundles.items():
                        pipe.publish(channel, json.dumps(payloads))
                    await pipe.execute()
            except (RedisError, OSError) as exc:
                self._lost += len(batch)
                log.warning("redis_hub_publish_failed", error=str(exc), lost=self._lost)
                await self._wait_for_redis()

    async def _wait_for_redis(self) -> None:
        """Refuse publishes until Redis answers again, so callers learn of the outage."""
        assert self._redis is not None
        self._writer_failing = True
        failures = 0
        while True:
            await asyncio.sleep(_RETRY_S[min(failures, len(_RETRY_S) - 1)])
            failures += 1
            try:
                await self._redis.ping()
            except (RedisError, OSError):
                continue
            self._writer_failing = False
            log.info("redis_hub_publish_recovered", lost=self._lost)
            return
