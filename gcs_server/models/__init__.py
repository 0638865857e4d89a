"""SQLAlchemy tables of the GCS. Import from here so every table is registered on ``Base.metadata``."""

from .audit import AuditEntry
from .base import Base, UtcDateTime, utc_now
from .delivery import Delivery, DeliveryPoint
from .history import CommandRecord, DeliveryEvent, TrackPoint
from .pad import Pad
from .parcel import Parcel
from .snapshot import CameraSnapshot
from .user import AuthSession, User
from .vehicle import OpsStatus, Vehicle
from .zone import Zone, ZoneKind

__all__ = [
    "AuditEntry",
    "AuthSession",
    "Base",
    "CameraSnapshot",
    "CommandRecord",
    "Delivery",
    "DeliveryEvent",
    "DeliveryPoint",
    "OpsStatus",
    "Pad",
    "Parcel",
    "TrackPoint",
    "User",
    "UtcDateTime",
    "Vehicle",
    "Zone",
    "ZoneKind",
    "utc_now",
]
