"""Print the JSON Schema the UI's TypeScript types are generated from.

Everything the browser reads: the live stream (``skydrop_contracts.live``: its
messages embed the agent's ``Telemetry`` and ``GeoPoint``), the shared enumerations
and agent-state sets, and the REST API's request and response bodies (the GCS's OpenAPI components). Run by
``npm run gen:types``; the test ``tests/ui/test_generated_types.py`` fails when the
committed types are out of date.
"""

from __future__ import annotations

import json
import sys
import tempfile
from enum import StrEnum
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from gcs_server.config import Settings  # noqa: E402
from gcs_server.main import create_app  # noqa: E402
from skydrop_contracts import enums, live  # noqa: E402
from skydrop_contracts.geo import GeoPoint  # noqa: E402


def _for_typescript(node: Any, always_sent: bool, in_properties: bool = False) -> Any:
    """Drop per-field titles and the siblings of references (both become extra types),
    spell tuples the draft-07 way, which the generator understands, and, for what the
    GCS sends (``always_sent``), require every field whose default is not null: it is
    always there (``type`` above all, so unions discriminate)."""
    if isinstance(node, list):
        return [_for_typescript(item, always_sent) for item in node]
    if not isinstance(node, dict):
        return node
    if "$ref" in node:
        return {"$ref": node["$ref"]}
    out: dict[str, Any] = {}
    for key, value in node.items():
        if key == "title" and in_properties:
            continue
        if key == "prefixItems":
            out["items"] = _for_typescript(value, always_sent)
            out["minItems"] = out["maxItems"] = len(value)
        elif key == "properties":
            out[key] = {
                n: _for_typescript(p, always_sent, in_properties=True) for n, p in value.items()
            }
        else:
            out[key] = _for_typescript(value, always_sent)
    if always_sent and isinstance(node.get("properties"), dict):
        defaults = [n for n, p in node["properties"].items() if p.get("default", None) is not None]
        out["required"] = sorted({*node.get("required", []), *defaults})
    return out


def _api_schemas() -> tuple[dict[str, Any], set[str]]:
    """The OpenAPI components of the GCS (references rewritten to ``$defs``) and the
    names of the request bodies among them."""
    with tempfile.TemporaryDirectory() as tmp:
        doc = create_app(Settings(data_dir=Path(tmp))).openapi()
    text = json.dumps(doc["components"]["schemas"]).replace("#/components/schemas/", "#/$defs/")
    requests = {
        ref.rsplit("/", 1)[1]
        for path in doc["paths"].values()
        for op in path.values()
        for media in op.get("requestBody", {}).get("content", {}).values()
        if (ref := media.get("schema", {}).get("$ref"))
    }
    return json.loads(text), requests


#: The state and status sets the UI reasons with, as string enumerations (gen-types.mjs gives
#: each enumeration a runtime list of its values too).
_STATE_SETS = {
    "AirborneState": (
        enums.AIRBORNE_STATES,
        "Agent states in which the agent is flying the vehicle (``hold`` is kept apart).",
    ),
    "TerminalState": (enums.TERMINAL_STATES, "Agent states that end a delivery."),
    "EndedDeliveryStatus": (
        enums.ENDED_DELIVERY_STATUSES,
        "Delivery statuses that are final.",
    ),
}


def schema() -> dict[str, Any]:
    frame = live.LIVE_FRAME.json_schema(mode="serialization", ref_template="#/$defs/{model}")
    subscribe = live.LiveSubscribe.model_json_schema(ref_template="#/$defs/{model}")
    defs: dict[str, Any] = {**frame.pop("$defs", {}), **subscribe.pop("$defs", {})}
    defs["LiveFrame"] = frame
    defs["LiveSubscribe"] = subscribe
    defs.setdefault("GeoPoint", GeoPoint.model_json_schema(mode="serialization"))
    api, requests = _api_schemas()
    defs.update({name: body for name, body in api.items() if name not in defs})
    for name in sorted(dir(enums)):
        value = getattr(enums, name)
        if isinstance(value, type) and issubclass(value, StrEnum) and value is not StrEnum:
            defs.setdefault(
                name, {"title": name, "type": "string", "enum": [m.value for m in value]}
            )
    for name, (members, description) in _STATE_SETS.items():
        defs[name] = {
            "title": name,
            "description": description,
            "type": "string",
            # In the enumeration's own order, so the generated list is stable.
            "enum": [m.value for m in type(next(iter(members))) if m in members],
        }
    # One root that reaches every definition, so the generator emits all of them.
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "SkydropContracts",
        "$defs": {name: _for_typescript(body, name not in requests) for name, body in defs.items()},
        "oneOf": [{"$ref": f"#/$defs/{name}"} for name in sorted(defs)],
    }


if __name__ == "__main__":
    json.dump(schema(), sys.stdout, indent=2, sort_keys=True)
    sys.stdout.write("\n")
