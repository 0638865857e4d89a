"""WGS-84 positions and the local NED frame.

Positions are latitude/longitude in degrees with altitude above mean sea level
in metres (AMSL). Local frames are North-East-Down in metres, projected about a
reference point with the azimuthal equidistant projection that PX4 uses
(``lib/geo``: ``MapProjection::project``/``reproject``), so that a local
position computed here matches what PX4 reports in LOCAL_POSITION_NED.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field

#: PX4's CONSTANTS_RADIUS_OF_EARTH, metres.
EARTH_RADIUS_M = 6_371_000.0


class GeoPoint(BaseModel):
    """A WGS-84 point: ``lat``/``lon`` in degrees, ``alt_amsl`` in metres above mean sea level."""

    model_config = ConfigDict(frozen=True, allow_inf_nan=False)

    lat: float = Field(ge=-90.0, le=90.0, description="latitude, degrees (WGS-84)")
    lon: float = Field(ge=-180.0, le=180.0, description="longitude, degrees (WGS-84)")
    alt_amsl: float = Field(description="altitude above mean sea level, metres")


@dataclass(frozen=True, slots=True)
class Ned:
    """An offset in a local North-East-Down frame, metres."""

    north_m: float
    east_m: float
    down_m: float

    def horizontal_norm_m(self) -> float:
        return math.hypot(self.north_m, self.east_m)


class LocalProjection:
    """PX4's azimuthal equidistant projection about a reference point."""

    def __init__(self, ref_lat_deg: float, ref_lon_deg: float, ref_alt_amsl_m: float = 0.0) -> None:
        self.ref_lat_rad = math.radians(ref_lat_deg)
        self.ref_lon_rad = math.radians(ref_lon_deg)
        self.ref_alt_amsl_m = ref_alt_amsl_m
        self._sin_ref_lat = math.sin(self.ref_lat_rad)
        self._cos_ref_lat = math.cos(self.ref_lat_rad)

    @classmethod
    def at(cls, point: GeoPoint) -> LocalProjection:
        return cls(point.lat, point.lon, point.alt_amsl)

    def project(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """Latitude/longitude (deg) to north/east (m) from the reference."""
        lat = math.radians(lat_deg)
        lon = math.radians(lon_deg)
        sin_lat, cos_lat = math.sin(lat), math.cos(lat)
        cos_d_lon = math.cos(lon - self.ref_lon_rad)
        arg = self._sin_ref_lat * sin_lat + self._cos_ref_lat * cos_lat * cos_d_lon
        c = math.acos(max(-1.0, min(1.0, arg)))
        k = 1.0 if abs(c) < 1e-12 else c / math.sin(c)
        north = (
            k
            * (self._cos_ref_lat * sin_lat - self._sin_ref_lat * cos_lat * cos_d_lon)
            * EARTH_RADIUS_M
        )
        east = k * cos_lat * math.sin(lon - self.ref_lon_rad) * EARTH_RADIUS_M
        return north, east

    def project_arrays(
        self, lat_deg: NDArray[np.float64], lon_deg: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``project`` for many points at once (zone outlines: thousands of vertices per request)."""
        lat = np.radians(lat_deg)
        d_lon = np.radians(lon_deg) - self.ref_lon_rad
        sin_lat, cos_lat = np.sin(lat), np.cos(lat)
        cos_d_lon = np.cos(d_lon)
        arg = self._sin_ref_lat * sin_lat + self._cos_ref_lat * cos_lat * cos_d_lon
        c = np.arccos(np.clip(arg, -1.0, 1.0))
        sin_c = np.sin(c)
        k = np.where(np.abs(c) < 1e-12, 1.0, c / np.where(sin_c == 0.0, 1.0, sin_c))
        north = (
            k
            * (self._cos_ref_lat * sin_lat - self._sin_ref_lat * cos_lat * cos_d_lon)
            * EARTH_RADIUS_M
        )
        east = k * cos_lat * np.sin(d_lon) * EARTH_RADIUS_M
        return north, east

    def reproject(self, north_m: float, east_m: float) -> tuple[float, float]:
        """North/east (m) from the reference to latitude/longitude (deg)."""
        x = north_m / EARTH_RADIUS_M
        y = east_m / EARTH_RADIUS_M
        c = math.hypot(x, y)
        if c < 1e-15:
            return math.degrees(self.ref_lat_rad), math.degrees(self.ref_lon_rad)
        sin_c, cos_c = math.sin(c), math.cos(c)
        lat = math.asin(cos_c * self._sin_ref_lat + x * sin_c * self._cos_ref_lat / c)
        lon = self.ref_lon_rad + math.atan2(
            y * sin_c, c * self._cos_ref_lat * cos_c - x * self._sin_ref_lat * sin_c
        )
        return math.degrees(lat), math.degrees(lon)

    def to_ned(self, point: GeoPoint) -> Ned:
        north, east = self.project(point.lat, point.lon)
        return Ned(north, east, self.ref_alt_amsl_m - point.alt_amsl)

    def to_geo(self, ned: Ned) -> GeoPoint:
        lat, lon = self.reproject(ned.north_m, ned.east_m)
        return GeoPoint(lat=lat, lon=lon, alt_amsl=self.ref_alt_amsl_m - ned.down_m)


def distance_m(a: GeoPoint, b: GeoPoint) -> float:
    """Horizontal great-circle distance between two points, metres."""
    north, east = LocalProjection.at(a).project(b.lat, b.lon)
    return math.hypot(north, east)


def distance_3d_m(a: GeoPoint, b: GeoPoint) -> float:
    """Straight-line distance between two points including the altitude change, metres."""
    return math.hypot(distance_m(a, b), b.alt_amsl - a.alt_amsl)


def bearing_rad(a: GeoPoint, b: GeoPoint) -> float:
    """Initial bearing from ``a`` to ``b``, radians clockwise from north, in [-pi, pi]."""
    north, east = LocalProjection.at(a).project(b.lat, b.lon)
    return math.atan2(east, north)
