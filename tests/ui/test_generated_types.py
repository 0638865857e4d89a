"""The UI's TypeScript types are generated from skydrop_contracts; this fails when a
contract changed and `npm run gen:types` (gcs_web/) was not run."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

from tests.support.services import service_missing
from tests.ui.sync_gcs import REPO

WEB = REPO / "gcs_web"


def test_generated_contract_types_are_up_to_date() -> None:
    if (
        shutil.which("node") is None
        or not (WEB / "node_modules" / "json-schema-to-typescript").is_dir()
    ):
        service_missing("node and gcs_web/node_modules are needed: run `make web`")
    schema = subprocess.run(
        [sys.executable, str(WEB / "scripts" / "dump_schema.py")],
        capture_output=True,
        check=True,
        timeout=60,
    ).stdout
    defs = json.loads(schema)["$defs"]
    assert {"LiveFrame", "Telemetry", "GeoPoint", "AgentState", "Role"} <= set(defs)
    check = subprocess.run(
        ["node", str(WEB / "scripts" / "gen-types.mjs"), "--check"],
        input=schema,
        capture_output=True,
        timeout=60,
        cwd=WEB,
    )
    assert check.returncode == 0, check.stderr.decode()
