"""Accounts: admin only, unique names, the last admin stays."""

from __future__ import annotations

from skydrop_contracts.enums import Role
from tests.support.gcs import Gcs
from tests.support.gcs_client import PASSWORD, expect


async def test_admin_creates_lists_updates_and_disables_users(gcs: Gcs) -> None:
    created = expect(
        await gcs.admin.post(
            "/api/users",
            json={
                "username": "mira",
                "password": PASSWORD,
                "role": "operator",
                "full_name": "Mira K",
            },
        ),
        201,
    )
    assert "password" not in created and "password_hash" not in created
    listing = expect(await gcs.admin.get("/api/users"), 200)
    assert "mira" in [u["username"] for u in listing["items"]] and listing["total"] == 4
    mira = await gcs.login("mira")
    updated = expect(
        await gcs.admin.patch(f"/api/users/{created['id']}", json={"role": "viewer"}), 200
    )
    assert updated["role"] == "viewer"
    assert (await mira.get("/api/auth/me")).status_code == 401  # a role change ends sessions
    expect(await gcs.admin.patch(f"/api/users/{created['id']}", json={"disabled": True}), 200)
    refused = await gcs.anon.post(
        "/api/auth/login", json={"username": "mira", "password": PASSWORD}
    )
    assert expect(refused, 403)["detail"] == "the account 'mira' is disabled"


async def test_usernames_are_unique_regardless_of_case(gcs: Gcs) -> None:
    expect(
        await gcs.admin.post(
            "/api/users", json={"username": "Pilot", "password": PASSWORD, "role": "viewer"}
        ),
        201,
    )
    clash = await gcs.admin.post(
        "/api/users", json={"username": "pilot", "password": PASSWORD, "role": "viewer"}
    )
    assert expect(clash, 409)["detail"] == "the username 'pilot' is taken"


async def test_bad_user_input_is_422(gcs: Gcs) -> None:
    for body in (
        {"username": "a b", "password": PASSWORD, "role": "viewer"},
        {"username": "ok", "password": "short", "role": "viewer"},
        {"username": "ok", "password": PASSWORD, "role": "pilot"},
        {"username": "ok", "password": PASSWORD, "role": "viewer", "extra": 1},
    ):
        expect(await gcs.admin.post("/api/users", json=body), 422)
    assert (await gcs.admin.get("/api/users/999999")).status_code == 404


async def test_the_last_active_admin_cannot_be_demoted_or_disabled(gcs: Gcs) -> None:
    me = expect(await gcs.admin.get("/api/auth/me"), 200)
    for change in ({"role": "operator"}, {"disabled": True}):
        refused = await gcs.admin.patch(f"/api/users/{me['id']}", json=change)
        assert "last active admin" in expect(refused, 409)["detail"]
    await gcs.add_user(Role.ADMIN, "second-admin")
    expect(await gcs.admin.patch(f"/api/users/{me['id']}", json={"role": "operator"}), 200)


async def test_only_admins_manage_users(gcs: Gcs) -> None:
    assert (
        await gcs.operator.post(
            "/api/users", json={"username": "x", "password": PASSWORD, "role": "admin"}
        )
    ).status_code == 403
    assert (await gcs.viewer.get("/api/users")).status_code == 403
