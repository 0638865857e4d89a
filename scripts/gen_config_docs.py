"""Write docs/configuration.md from the settings classes themselves.

Every setting of the GCS (``gcs_server.config.Settings``), the agent
(``drone_agent.config.AgentSettings``, with the landing's ``LandingConfig``) and the
simulator (``drone_agent.sim.config.SimSettings``) is listed with how it is set, its
type, default, bounds and description, so the reference cannot drift from the code::

    python -m scripts.gen_config_docs           # rewrite docs/configuration.md
    python -m scripts.gen_config_docs --check   # exit 1 if the file is stale (the docs test)
"""

from __future__ import annotations

import argparse
import enum
import functools
import inspect
import sys
import types
import typing
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import annotated_types
from pydantic import BaseModel, SecretStr
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

REPO = Path(__file__).resolve().parents[1]
OUTPUT = REPO / "docs" / "configuration.md"
COMMAND = "python -m scripts.gen_config_docs"


# ----------------------------------------------------------------- values and types


def _value(value: Any) -> str:
    """A default as a reader would write it (paths relative to the repository)."""
    if value is None:
        return "none"
    if isinstance(value, SecretStr):
        return "*(empty)*" if not value.get_secret_value() else "*(secret)*"
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, enum.Enum):
        return f"`{value.value}`"
    if isinstance(value, Path):
        if value.is_absolute():
            try:
                value = value.relative_to(REPO)
            except ValueError:
                pass
        return f"`{value.as_posix()}`"
    if isinstance(value, str):
        return f"`{value}`" if value else "*(empty)*"
    if isinstance(value, tuple | list):
        return f"`{', '.join(_plain(v) for v in value)}`" if value else "*(none)*"
    if isinstance(value, dict):
        return f"`{value}`" if value else "*(none)*"
    return f"`{_plain(value)}`"


def _plain(value: Any) -> str:
    if isinstance(value, enum.Enum):
        return str(value.value)
    if isinstance(value, float):
        return f"{value:g}" if abs(value) < 1e15 else repr(value)
    return str(value)


def _type(annotation: Any) -> str:
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin is typing.Annotated:
        return _type(args[0])
    if origin is typing.Literal:
        return " | ".join(f"`{a}`" for a in args)
    if origin in (typing.Union, types.UnionType):
        named = [_type(a) for a in args if a is not type(None)]
        return " | ".join(named) + (" or none" if type(None) in args else "")
    if origin in (tuple, list):
        inner = [_type(a) for a in args if a is not Ellipsis]
        if origin is tuple and len(set(inner)) == 1 and Ellipsis not in args:
            return f"{len(inner)} × {inner[0]}"
        return f"list of {inner[0]}" if inner else "list"
    if origin is dict:
        return f"table of {_type(args[1])}" if args else "table"
    if inspect.isclass(annotation):
        if issubclass(annotation, enum.Enum):
            return " | ".join(f"`{m.value}`" for m in annotation)
        return {
            bool: "bool",
            int: "int",
            float: "float",
            str: "text",
            Path: "path",
            SecretStr: "secret text",
        }.get(annotation, annotation.__name__)
    return str(annotation)


_BOUNDS: list[tuple[type, str, str]] = [
    (annotated_types.Gt, "gt", "> {}"),
    (annotated_types.Ge, "ge", "≥ {}"),
    (annotated_types.Lt, "lt", "< {}"),
    (annotated_types.Le, "le", "≤ {}"),
    (annotated_types.MinLen, "min_length", "length ≥ {}"),
    (annotated_types.MaxLen, "max_length", "length ≤ {}"),
]


def _constraints(metadata: list[Any]) -> list[str]:
    out = []
    for item in metadata:
        for kind, attr, text in _BOUNDS:
            if isinstance(item, kind):
                out.append(text.format(_plain(getattr(item, attr))))
        pattern = getattr(item, "pattern", None)
        if isinstance(pattern, str):
            out.append(f"matches `{pattern}`")
    return out


def _bounds(info: FieldInfo) -> str:
    """Bounds of the field, and of each element of a tuple of bounded numbers."""
    found = _constraints(info.metadata)
    if not found:
        for arg in typing.get_args(info.annotation):
            if typing.get_origin(arg) is typing.Annotated:
                for extra in typing.get_args(arg)[1:]:
                    found = _constraints(getattr(extra, "metadata", [extra]))
                if found:
                    found = [f"each {b}" for b in found]
                    break
    return ", ".join(found)


def _default(info: FieldInfo) -> Any:
    if info.default_factory is not None:
        return info.default_factory()  # type: ignore[call-arg]
    return None if info.default is PydanticUndefined else info.default


def _submodel(annotation: Any) -> type[BaseModel] | None:
    return annotation if inspect.isclass(annotation) and issubclass(annotation, BaseModel) else None


def _doc(model: type[BaseModel]) -> str:
    doc = model.__doc__ or ""
    if doc.startswith(("A base class for", "Usage docs")):  # pydantic's own
        return ""
    return " ".join(inspect.cleandoc(doc).split("\n\n")[0].split()).replace("``", "`")


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("``", "`").replace("|", "\\|")


# ----------------------------------------------------------------- tables


@dataclass(frozen=True)
class Section:
    """One table: a model's scalar fields, each named by ``name_of``."""

    heading: str
    model: type[BaseModel]
    name_of: Callable[[str], str]
    intro: str | None = None  # None: the model's docstring


def _table(section: Section) -> Iterator[str]:
    if section.heading:
        yield f"{section.heading}\n"
    intro = _doc(section.model) if section.intro is None else section.intro
    if intro:
        yield f"{intro}\n"
    yield "| setting | type | default | bounds | meaning |"
    yield "|---|---|---|---|---|"
    for name, info in section.model.model_fields.items():
        if _submodel(info.annotation):
            continue
        cells = [
            section.name_of(name),
            _type(info.annotation),
            _value(_default(info)),
            _bounds(info),
            info.description or "",
        ]
        yield "| " + " | ".join(_cell(c) for c in cells) + " |"
    yield ""


def _nested(
    model: type[BaseModel],
    level: int,
    path: tuple[str, ...],
    name_of: Callable[..., str],
    title_of: Callable[[tuple[str, ...]], str] = lambda p: f"`{'.'.join(p)}`",
) -> Iterator[Section]:
    for name, info in model.model_fields.items():
        sub = _submodel(info.annotation)
        if sub is None:
            continue
        sub_path = (*path, name)
        yield Section(
            f"{'#' * level} {title_of(sub_path)}",
            sub,
            functools.partial(name_of, sub_path),
            info.description,
        )
        yield from _nested(sub, level + 1, sub_path, name_of, title_of)


def _agent_name(path: tuple[str, ...], field: str) -> str:
    env = "SKYDROP_AGENT_" + "__".join(p.upper() for p in (*path, field))
    return f"`{'.'.join((*path, field))}`<br>`{env}`"


_SIM_FILE_SECTION = {"airframe": "vehicle", "battery": "vehicle"}


def _sim_name(path: tuple[str, ...], field: str) -> str:
    """Where a simulator setting lives in a world file (the top-level ones are flags)."""
    if path[0] == "battery":
        return f"`[vehicle] battery_{field}`"
    if path[0] == "link":
        return f"`{field}` (a flag)"
    section = ".".join((_SIM_FILE_SECTION.get(path[0], path[0]), *path[1:]))
    return f"`[{section}] {field}`"


def _sim_title(path: tuple[str, ...]) -> str:
    if path[0] == "battery":
        return "World file: `[vehicle]`, battery"
    if path[0] == "link":
        return "MAVLink ports and ids (flags)"
    section = ".".join((_SIM_FILE_SECTION.get(path[0], path[0]), *path[1:]))
    return f"World file: `[{section}]`"


def _sim_top(name: str) -> str:
    if name == "params":
        return "`[vehicle.params]`"
    if name in ("health_checks_s", "start_yaw_deg"):
        return f"`[vehicle] {name}`"
    return f"`{name}` (a flag)"


def render() -> str:
    from drone_agent.config import AgentSettings
    from drone_agent.sim.config import SimSettings
    from gcs_server.config import Settings

    sections: list[Section | str] = [
        f"<!-- Generated by `{COMMAND}` from the settings classes; do not edit. -->\n",
        "# Configuration reference\n",
        "At the end of this page you will know every setting of the GCS, the agent and the "
        "simulator: how to set it, its type, its default and its bounds. A value out of bounds "
        "stops the program at start with a message naming the setting.\n",
        "This page is generated from the settings classes (`gcs_server/config.py`, "
        "`drone_agent/config.py` with `drone_agent/vision/config.py`, "
        f"`drone_agent/sim/config.py`) by `{COMMAND}`; `tests/test_docs.py` fails when it is "
        "stale.\n",
        "## GCS\n",
        "`skydrop-gcs` reads `SKYDROP_*` environment variables and a `.env` file in the working "
        "directory, once at start. `--database-url` and `--data-dir` before the command "
        "(`skydrop-gcs --data-dir /srv/skydrop serve`) and `serve --host/--port` override them.\n",
        Section("", Settings, lambda name: f"`SKYDROP_{name.upper()}`", ""),
        "## Agent\n",
        "`skydrop-agent` reads, lowest to highest priority: the defaults below, a TOML file "
        "(`--config` or `SKYDROP_AGENT_CONFIG`; sections as `[flight]`, `[landing]`), "
        "`SKYDROP_AGENT_*` environment variables (sections joined with `__`), a `.env` file, "
        "then its flags (`skydrop-agent --help`). A delivery's own landing settings (drop "
        "tolerance, vision, marker not found) come from the GCS with the delivery.\n",
        Section("", AgentSettings, lambda name: _agent_name((), name), ""),
        *_nested(AgentSettings, 3, (), _agent_name),
        "## Simulator\n",
        "`skydrop-sim` reads its world file (`--world`, default "
        "`drone_agent/sim/worlds/default.toml`): the geometry, then the sections below. Flags "
        "(`skydrop-sim --help`) win over the file; `--param NAME=VALUE` sets a PX4 parameter, "
        "and `PX4_SIM_SPEED_FACTOR` sets the speed factor when no flag does.\n",
        Section("", SimSettings, _sim_top, ""),
        *_nested(SimSettings, 3, (), _sim_name, _sim_title),
    ]
    lines: list[str] = []
    for section in sections:
        if isinstance(section, str):
            lines.append(section)
        else:
            lines.extend(_table(section))
    return "\n".join(lines).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if the file is stale")
    parser.add_argument("--output", type=Path, default=OUTPUT)
    args = parser.parse_args(argv)
    text = render()
    if args.check:
        current = args.output.read_text() if args.output.exists() else ""
        if current != text:
            print(f"{args.output} is stale: run `{COMMAND}`", file=sys.stderr)
            return 1
        return 0
    args.output.write_text(text)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
