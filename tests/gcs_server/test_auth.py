"""Login, sessions (bearer and cookie), logout, throttling, roles."""

from __future__ import annotations

from collections.abc import Awaitable, Callable

import httpx
from sqlalchemy import func, select

from gcs_server.models import AuditEntry, AuthSession
from skydrop_contracts.enums import Role
from tests.support.gcs import Gcs
from tests.support.gcs_client import PASSWORD, expect


async def test_login_answers_a_bearer_token_and_an_httponly_strict_cookie(gcs: Gcs) -> None:
    username = await gcs.add_user(Role.OPERATOR)
    response = await gcs.anon.post(
        "/api/auth/login", json={"username": username, "password": PASSWORD}
    )
    body = expect(response, 200)
    assert body["token_type"] == "bearer" and body["user"]["role"] == "operator"
    cookie = response.headers["set-cookie"].lower()
    assert "skydrop_session=" in cookie and "httponly" in cookie and "samesite=strict" in cookie
    me = await gcs.anon.get(
        "/api/auth/me", headers={"Authorization": f"Bearer {body['access_token']}"}
    )
    assert expect(me, 200)["username"] == username
    async with gcs.runtime.sessions() as session:
        stored = (await session.scalars(select(AuthSession.token_hash))).all()
    assert body["access_token"] not in stored  # only its hash is kept


async def test_the_browser_cookie_authenticates_and_cross_origin_writes_are_refused(
    gcs: Gcs,
) -> None:
    username = await gcs.add_user(Role.OPERATOR)
    browser = httpx.AsyncClient(
        transport=httpx.ASGITransport(app=gcs.app), base_url="http://testserver"
    )
    async with browser:
        expect(
            await browser.post(
                "/api/auth/login", json={"username": username, "password": PASSWORD}
            ),
            200,
        )
        assert expect(await browser.get("/api/auth/me"), 200)["username"] == username
        parcel = {
            "weight_kg": 1,
            "recipient_name": "A",
            "recipient_phone": "+1 555 0100",
            "recipient_address": "B",
        }
        same = await browser.post(
            "/api/parcels", json=parcel, headers={"Origin": "http://testserver"}
        )
        expect(same, 201)
        cross = await browser.post(
            "/api/parcels", json=parcel, headers={"Origin": "http://evil.example"}
        )
        assert expect(cross, 403)["detail"] == "cross-origin request refused"
        expect(await browser.post("/api/auth/logout"), 204)
        assert (await browser.get("/api/auth/me")).status_code == 401


async def test_wrong_password_and_unknown_user_get_the_same_401(gcs: Gcs) -> None:
    username = await gcs.add_user(Role.VIEWER)
    wrong = await gcs.anon.post(
        "/api/auth/login", json={"username": username, "password": "not it at all"}
    )
    unknown = await gcs.anon.post(
        "/api/auth/login", json={"username": "nobody", "password": "whatever1"}
    )
    assert expect(wrong, 401) == expect(unknown, 401) == {"detail": "wrong username or password"}
    async with gcs.runtime.sessions() as session:
        failures = await session.scalar(
            select(func.count()).where(AuditEntry.action == "auth.login_failed")
        )
    assert failures == 2


async def test_repeated_failures_are_throttled_per_user_and_client(
    make_gcs: Callable[..., Awaitable[Gcs]],
) -> None:
    gcs = await make_gcs(login_max_failures=3, login_window_s=600)
    victim = await gcs.add_user(Role.OPERATOR)
    for _ in range(3):
        expect(
            await gcs.anon.post(
                "/api/auth/login", json={"username": victim, "password": "guess-guess"}
            ),
            401,
        )
    throttled = await gcs.anon.post(
        "/api/auth/login", json={"username": victim, "password": PASSWORD}
    )
    assert throttled.status_code == 429  # even the right password waits
    assert 1 <= int(throttled.headers["retry-after"]) <= 600
    assert "too many failed logins" in throttled.json()["detail"]
    # Another account from the same client is not locked by the victim's failures.
    other = await gcs.add_user(Role.OPERATOR)
    expect(
        await gcs.anon.post("/api/auth/login", json={"username": other, "password": PASSWORD}), 200
    )


async def test_no_login_is_401_and_a_viewer_cannot_act(gcs: Gcs) -> None:
    assert expect(await gcs.anon.get("/api/parcels"), 401)["detail"].startswith("log in first")
    assert (
        await gcs.anon.get("/api/parcels", headers={"Authorization": "Bearer nonsense"})
    ).status_code == 401
    expect(await gcs.viewer.get("/api/parcels"), 200)
    refused = await gcs.viewer.post("/api/parcels", json={})
    assert (
        expect(refused, 403)["detail"]
        == "viewer accounts cannot do this; it needs admin or operator"
    )
    assert (await gcs.operator.get("/api/users")).status_code == 403


async def test_logout_ends_only_that_session(gcs: Gcs) -> None:
    username = await gcs.add_user(Role.OPERATOR)
    first, second = await gcs.login(username), await gcs.login(username)
    expect(await first.post("/api/auth/logout"), 204)
    assert (await first.get("/api/auth/me")).status_code == 401
    expect(await second.get("/api/auth/me"), 200)


async def test_password_change_needs_the_current_one_and_ends_other_sessions(gcs: Gcs) -> None:
    username = await gcs.add_user(Role.OPERATOR)
    this, other = await gcs.login(username), await gcs.login(username)
    bad = await this.post(
        "/api/auth/password", json={"current_password": "nope", "new_password": "new password 1"}
    )
    assert expect(bad, 403)["detail"] == "the current password is wrong"
    ok = await this.post(
        "/api/auth/password", json={"current_password": PASSWORD, "new_password": "new password 1"}
    )
    expect(ok, 204)
    expect(await this.get("/api/auth/me"), 200)
    assert (await other.get("/api/auth/me")).status_code == 401
    await gcs.login(username, "new password 1")


async def test_an_expired_session_is_refused(make_gcs: Callable[..., Awaitable[Gcs]]) -> None:
    gcs = await make_gcs()
    async with gcs.runtime.sessions() as session:
        for row in (await session.scalars(select(AuthSession))).all():
            row.expires_at = row.created_at
        await session.commit()
    assert (
        expect(await gcs.operator.get("/api/auth/me"), 401)["detail"]
        == "the session has expired or was ended; log in again"
    )
