"""``skydrop-gcs``: serve the GCS, migrate its database, create users and vehicles.

Global flags override the matching ``SKYDROP_*`` settings.
"""

from __future__ import annotations

import argparse
import asyncio
import getpass
import sys
from collections.abc import Sequence
from typing import Any

from pydantic import ValidationError

from skydrop_contracts.enums import Role
from skydrop_contracts.geo import GeoPoint

from . import migrate
from .config import Settings
from .db import create_engine_for, session_factory
from .errors import DomainError
from .logs import configure_logging
from .schemas.users import UserCreate
from .schemas.vehicles import VehicleCreate
from .security import PasswordHasher
from .services import users, vehicles
from .services.audit import SYSTEM


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="skydrop-gcs", description="Skydrop ground control station"
    )
    parser.add_argument("--database-url", help="SQLAlchemy URL (SKYDROP_DATABASE_URL)")
    parser.add_argument("--data-dir", help="data folder (SKYDROP_DATA_DIR)")
    commands = parser.add_subparsers(dest="command", required=True)

    serve = commands.add_parser("serve", help="run the HTTP server")
    serve.add_argument("--host", help="listen address (SKYDROP_HOST)")
    serve.add_argument("--port", type=int, help="listen port (SKYDROP_PORT)")

    db = commands.add_parser("db", help="database schema")
    db_commands = db.add_subparsers(dest="db_command", required=True)
    upgrade = db_commands.add_parser(
        "upgrade", help="migrate the schema up (to the newest by default)"
    )
    upgrade.add_argument("revision", nargs="?", default="head")
    downgrade = db_commands.add_parser(
        "downgrade", help="migrate the schema down to REVISION ('base': empty)"
    )
    downgrade.add_argument("revision")
    db_commands.add_parser("current", help="print the schema revision of the database")

    create_user = commands.add_parser(
        "create-user", help="add an operator account; the password is read from stdin"
    )
    create_user.add_argument("username")
    create_user.add_argument("--role", choices=[r.value for r in Role], default=Role.OPERATOR.value)
    create_user.add_argument("--full-name", default="")

    add_vehicle = commands.add_parser(
        "add-vehicle", help="register a vehicle and print its agent token once"
    )
    add_vehicle.add_argument("name")
    add_vehicle.add_argument(
        "--home-lat", type=float, required=True, help="home pad latitude, degrees"
    )
    add_vehicle.add_argument(
        "--home-lon", type=float, required=True, help="home pad longitude, degrees"
    )
    add_vehicle.add_argument(
        "--home-alt", type=float, required=True, help="home pad altitude AMSL, metres"
    )
    add_vehicle.add_argument("--description", default="")
    return parser


def load_settings(args: argparse.Namespace) -> Settings:
    overrides: dict[str, Any] = {
        name: value
        for name in ("database_url", "data_dir", "host", "port")
        if (value := getattr(args, name, None)) is not None
    }
    return Settings(**overrides)


def _read_password(username: str) -> str:
    if sys.stdin.isatty():
        first = getpass.getpass(f"password for {username}: ")
        if first != getpass.getpass("again: "):
            raise SystemExit("the passwords differ")
        return first
    return sys.stdin.readline().rstrip("\r\n")


async def _create_user(settings: Settings, data: UserCreate) -> None:
    engine = create_engine_for(settings.database_url)
    try:
        await migrate.check_schema(engine)
        async with session_factory(engine)() as session:
            user = await users.create_user(session, PasswordHasher(settings), SYSTEM, data)
        print(f"created {user.role.value} {user.username!r} (id {user.id})")
    finally:
        await engine.dispose()


async def _add_vehicle(settings: Settings, data: VehicleCreate) -> None:
    engine = create_engine_for(settings.database_url)
    try:
        await migrate.check_schema(engine)
        async with session_factory(engine)() as session:
            vehicle, token = await vehicles.register_vehicle(session, settings, SYSTEM, data)
        print(f"registered vehicle {vehicle.name!r} (id {vehicle.id})", file=sys.stderr)
        print(
            "agent token (shown once; give it to the agent as SKYDROP_AGENT_TOKEN):",
            file=sys.stderr,
        )
        print(token)
    finally:
        await engine.dispose()


def _serve(settings: Settings) -> None:
    import uvicorn

    from .api.ws import UVICORN_WS_OPTIONS
    from .main import create_app

    configure_logging(settings.log_level, settings.log_json)
    migrate.check_schema_sync(
        settings.database_url
    )  # a clear message instead of a failed startup trace
    uvicorn.run(
        create_app(settings),
        host=settings.host,
        port=settings.port,
        log_config=None,
        proxy_headers=False,
        **UVICORN_WS_OPTIONS,
    )


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        settings = load_settings(args)
        if args.command == "serve":
            _serve(settings)
        elif args.command == "db":
            if args.db_command == "upgrade":
                migrate.upgrade(settings.database_url, args.revision)
                print(f"database at revision {migrate.current_revision(settings.database_url)}")
            elif args.db_command == "downgrade":
                migrate.downgrade(settings.database_url, args.revision)
                print(
                    f"database at revision {migrate.current_revision(settings.database_url) or 'base (empty)'}"
                )
            else:
                print(
                    migrate.current_revision(settings.database_url) or "empty (no Skydrop schema)"
                )
        elif args.command == "create-user":
            password = _read_password(args.username)
            data = UserCreate(
                username=args.username,
                password=password,
                role=Role(args.role),
                full_name=args.full_name,
            )
            asyncio.run(_create_user(settings, data))
        elif args.command == "add-vehicle":
            home = GeoPoint(lat=args.home_lat, lon=args.home_lon, alt_amsl=args.home_alt)
            asyncio.run(
                _add_vehicle(
                    settings, VehicleCreate(name=args.name, description=args.description, home=home)
                )
            )
    except ValidationError as exc:
        print(f"skydrop-gcs: invalid input: {exc}", file=sys.stderr)
        return 2
    except (DomainError, migrate.SchemaOutOfDate) as exc:
        print(f"skydrop-gcs: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
