"""The topics that travel over the hub."""

from __future__ import annotations

#: Browser live messages (``skydrop_contracts.live``), one JSON object per message.
LIVE = "live"


def vehicle(vehicle_id: int) -> str:
    """Control messages for the GCS process that holds this vehicle's agent link."""
    return f"vehicle.{vehicle_id}"
