"""Vehicle presence: online while telemetry flows, stale when it is late, offline when it stops."""

from __future__ import annotations

from skydrop_contracts.enums import VehicleStatus


def presence_status(
    connected: bool, silent_s: float, stale_after_s: float, offline_after_s: float
) -> VehicleStatus:
    """The status of a vehicle whose link is ``connected`` and that has been silent ``silent_s``.

    ``silent_s`` runs from the latest telemetry (or from the hello while none
    came yet). A socket that is still open but silent past ``offline_after_s``
    is a half-open link: offline.
    """
    if not connected or silent_s > offline_after_s:
        return VehicleStatus.OFFLINE
    if silent_s > stale_after_s:
        return VehicleStatus.STALE
    return VehicleStatus.ONLINE
