"""The ``Vehicle`` over MAVSDK, one module per capability as MAVSDK's plugins are split."""

from .vehicle import MavsdkVehicle

__all__ = ["MavsdkVehicle"]
