"""docker-compose.yml's vehicle services: every service, port, flag and variable they name exists."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

from drone_agent.config import AgentSettings
from drone_agent.main import parse_args
from drone_agent.sim.cli import _parser as sim_parser

ROOT = Path(__file__).resolve().parents[2]
COMPOSE: dict[str, Any] = yaml.safe_load((ROOT / "docker-compose.yml").read_text())
SERVICES: dict[str, Any] = COMPOSE["services"]
VEHICLES = [("sim", "agent"), ("px4", "agent-px4")]


@pytest.mark.parametrize(("autopilot", "agent"), VEHICLES)
def test_each_agent_shares_its_autopilots_loopback_and_reaches_the_gcs(
    autopilot: str, agent: str
) -> None:
    a = SERVICES[agent]
    assert a["network_mode"] == f"service:{autopilot}" and autopilot in SERVICES
    assert a["profiles"] == SERVICES[autopilot]["profiles"]
    args = parse_args(a["command"][1:])  # the agent's own parser accepts every flag
    assert a["command"][0] == "skydrop-agent"
    assert args.autopilot_url == "udpin://0.0.0.0:14540"  # PX4 SITL's API link, instance 0
    host_port = args.gcs_url.split("//", 1)[1].split("/", 1)[0]
    host, port = host_port.split(":")
    assert host in SERVICES and port == SERVICES["gcs"]["ports"][0].rsplit(":", 1)[1]
    assert args.gcs_url.endswith("/api/agent/link")
    for dependency in a["depends_on"]:
        assert dependency in SERVICES
    for volume in a["volumes"]:
        assert volume.split(":", 1)[0] in COMPOSE["volumes"]


@pytest.mark.parametrize("agent", [a for _, a in VEHICLES])
def test_agent_variables_are_agent_settings(agent: str) -> None:
    fields = set(AgentSettings.model_fields)
    for name in SERVICES[agent]["environment"]:
        assert name.startswith("SKYDROP_AGENT_")
        assert name.removeprefix("SKYDROP_AGENT_").lower() in fields, name


def test_the_simulator_sends_where_the_agent_listens() -> None:
    sim = SERVICES["sim"]
    assert sim["command"][0] == "skydrop-sim"
    args = sim_parser().parse_args(sim["command"][1:])
    agent_port = int(parse_args(SERVICES["agent"]["command"][1:]).autopilot_url.rsplit(":", 1)[1])
    assert args.api_remote_port == agent_port
    camera = parse_args(SERVICES["agent"]["command"][1:]).camera_source
    assert camera == f"http://127.0.0.1:{args.camera_port}/stream.mjpg"  # the shared loopback
    for service in ("sim", "agent", "agent-px4"):
        build = SERVICES[service]["build"]
        assert (ROOT / build["context"] / build["dockerfile"]).is_file()


def test_px4_is_a_pinned_published_image() -> None:
    image = SERVICES["px4"]["image"]
    name, _, tag = image.partition(":")
    assert name == "jonasvautherin/px4-gazebo-headless" and tag and tag != "latest"
