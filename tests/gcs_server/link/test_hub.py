"""The hub, both implementations: order, isolation, fan-out, unsubscribe, overflow."""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Callable
from urllib.parse import urlparse

import pytest

from gcs_server.hub.base import Hub, HubError, HubMessage, Subscription
from gcs_server.hub.redis import RedisHub
from tests.support.tcp_proxy import TcpProxy

from .conftest import require_redis


async def next_message(subscription: Subscription, timeout_s: float = 5.0) -> HubMessage:
    async with asyncio.timeout(timeout_s):
        return await subscription.get()


async def receive(subscription: Subscription, count: int) -> list[HubMessage]:
    return [await next_message(subscription) for _ in range(count)]


async def test_messages_arrive_in_order_on_their_topic_only(hub: Hub) -> None:
    async with await hub.subscribe(["a"]) as on_a, await hub.subscribe(["b"]) as on_b:
        for i in range(500):
            await hub.publish("a", f"a{i}")
        await hub.publish("b", "b0")
        got_a = [m.payload for m in await receive(on_a, 500)]
        got_b = await next_message(on_b)
        assert got_a == [f"a{i}" for i in range(500)]
        assert (got_b.topic, got_b.payload) == ("b", "b0")
        assert on_b.get_nowait() is None


async def test_every_subscriber_gets_every_message(hub: Hub) -> None:
    subscriptions = [await hub.subscribe(["t", "u"]) for _ in range(3)]
    await hub.publish("t", "x")
    await hub.publish("u", "y")
    for subscription in subscriptions:
        got = [(m.topic, m.payload) for m in await receive(subscription, 2)]
        assert got == [("t", "x"), ("u", "y")]
        await subscription.aclose()
    assert not hub.has_subscribers("t")


async def test_unsubscribed_receives_nothing_more(hub: Hub) -> None:
    keep = await hub.subscribe(["t"])
    gone = await hub.subscribe(["t"])
    await gone.aclose()
    await hub.publish("t", "after")
    assert (await next_message(keep)).payload == "after"
    assert gone.get_nowait() is None
    await keep.aclose()


async def test_a_full_subscriber_drops_and_counts(hub: Hub) -> None:
    slow = await hub.subscribe(["t"], maxsize=3)
    fast = await hub.subscribe(["t"])
    for i in range(10):
        await hub.publish("t", str(i))
    got_fast = [m.payload for m in await receive(fast, 10)]
    assert got_fast == [str(i) for i in range(10)]
    assert [m.payload for m in await receive(slow, 3)] == ["0", "1", "2"]
    assert slow.dropped == 7
    await slow.aclose()
    await fast.aclose()


@pytest.mark.redis
async def test_redis_hubs_share_topics_across_processes(make_hub: Callable[[str], Hub]) -> None:
    one, two = make_hub("redis"), make_hub("redis")
    await one.start()
    await two.start()
    on_two = await two.subscribe(["live"])
    on_one = await one.subscribe(["live"])
    await one.publish("live", "from-one")
    await two.publish("live", "from-two")
    for subscription in (on_one, on_two):
        got = {m.payload for m in await receive(subscription, 2)}
        assert got == {"from-one", "from-two"}


@pytest.mark.redis
async def test_redis_prefixes_isolate_deployments(make_hub: Callable[[str], Hub]) -> None:
    mine = make_hub("redis")
    await mine.start()
    assert isinstance(mine, RedisHub)
    other = RedisHub(mine._url, prefix="someone-else:")
    await other.start()
    try:
        subscription = await mine.subscribe(["live"])
        await other.publish("live", "not for you")
        await mine.publish("live", "for you")
        assert (await next_message(subscription)).payload == "for you"
        assert subscription.get_nowait() is None
    finally:
        await other.aclose()


async def test_redis_unreachable_is_a_clear_error() -> None:
    hub = RedisHub("redis://127.0.0.1:1/0")
    with pytest.raises(HubError, match="unreachable"):
        await hub.start()
    with pytest.raises(HubError, match="not started"):
        await hub.publish("t", "x")


@pytest.mark.redis
async def test_redis_outage_is_reported_and_survived(redis_prefix: str) -> None:
    target = urlparse(require_redis())
    proxy = await TcpProxy.start(target.hostname or "127.0.0.1", target.port or 6379)
    hub = RedisHub(f"redis://127.0.0.1:{proxy.port}/0", redis_prefix)
    await hub.start()
    try:
        subscription = await hub.subscribe(["live"])
        await hub.publish("live", "before")
        assert (await next_message(subscription)).payload == "before"
        proxy.cut()

        async def refused() -> bool:
            try:
                await hub.publish("live", "lost")
            except HubError:
                return True
            await asyncio.sleep(0.05)
            return False

        async with asyncio.timeout(5):
            while not await refused():
                pass  # the writer notices the outage on its next batch
        proxy.restore()
        async with asyncio.timeout(15):
            while True:  # publishing resumes once Redis answers, the subscription is renewed
                with contextlib.suppress(HubError):
                    await hub.publish("live", "after")
                with contextlib.suppress(TimeoutError):
                    if (await next_message(subscription, 0.5)).payload == "after":
                        break
    finally:
        await hub.aclose()
        await proxy.close()
