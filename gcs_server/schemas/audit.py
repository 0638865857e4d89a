from __future__ import annotations

from datetime import datetime
from typing import Any

from .common import OutModel


class AuditOut(OutModel):
    id: int
    at: datetime
    user_id: int | None
    actor: str
    action: str
    entity_type: str
    entity_id: str | None
    detail: dict[str, Any]
