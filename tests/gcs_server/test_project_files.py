"""docker-compose.yml hangs together."""

from __future__ import annotations

from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]


def test_compose_file_references_resolve() -> None:
    compose = yaml.safe_load((ROOT / "docker-compose.yml").read_text())
    services = compose["services"]
    assert {"gcs", "postgres", "redis"} <= set(services)
    for name, service in services.items():
        assert "image" in service or "build" in service, name
        if "build" in service:
            assert (
                ROOT / service["build"].get("context", ".") / service["build"]["dockerfile"]
            ).is_file(), name
        for dependency, condition in service.get("depends_on", {}).items():
            assert dependency in services, (name, dependency)
            if condition.get("condition") == "service_healthy":
                assert "healthcheck" in services[dependency], dependency
        for volume in service.get("volumes", []):
            source = volume.split(":", 1)[0]
            if not source.startswith((".", "/")):
                assert source in compose.get("volumes", {}), (name, source)
    gcs_env = services["gcs"]["environment"]
    assert (
        gcs_env["SKYDROP_DATABASE_URL"].startswith("postgresql://")
        and "@postgres:" in gcs_env["SKYDROP_DATABASE_URL"]
    )
    assert gcs_env["SKYDROP_REDIS_URL"].startswith("redis://redis:")
