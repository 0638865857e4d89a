"""Mission items as PX4 stores them, and PX4's upload check (``parse_mavlink_mission_item``).

An item is accepted or refused one by one during the upload, exactly as PX4's
mission manager does: a coordinate item needs a global frame (AMSL or
relative-to-home altitude, float or int coordinates), a command-only item
needs MAV_FRAME_MISSION, and the command must be one PX4 knows in that frame;
otherwise the upload stops at that item with MAV_MISSION_UNSUPPORTED (or
MAV_MISSION_UNSUPPORTED_FRAME / MAV_MISSION_INVALID_PARAM1), and the stored
mission is unchanged. Downloads return global items in the int frames
(GLOBAL_INT or GLOBAL_RELATIVE_ALT_INT), as PX4 does.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, replace

from pymavlink.dialects.v20 import common as mav

_GLOBAL_AMSL = (mav.MAV_FRAME_GLOBAL, mav.MAV_FRAME_GLOBAL_INT)
_GLOBAL_RELATIVE = (mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)

#: Commands PX4 accepts with a global frame (coordinates).
NAV_COMMANDS = frozenset(
    {
        mav.MAV_CMD_NAV_WAYPOINT,
        mav.MAV_CMD_NAV_LOITER_UNLIM,
        mav.MAV_CMD_NAV_LOITER_TIME,
        mav.MAV_CMD_NAV_LAND,
        mav.MAV_CMD_NAV_TAKEOFF,
        mav.MAV_CMD_NAV_LOITER_TO_ALT,
        mav.MAV_CMD_DO_SET_ROI_LOCATION,
        mav.MAV_CMD_NAV_VTOL_TAKEOFF,
        mav.MAV_CMD_NAV_VTOL_LAND,
        mav.MAV_CMD_CONDITION_GATE,
        mav.MAV_CMD_NAV_FENCE_RETURN_POINT,
    }
)
#: Commands PX4 accepts with MAV_FRAME_MISSION (no coordinates).
DO_COMMANDS = frozenset(
    {
        mav.MAV_CMD_DO_JUMP,
        mav.MAV_CMD_DO_WINCH,
        mav.MAV_CMD_DO_GRIPPER,
        mav.MAV_CMD_DO_CHANGE_SPEED,
        mav.MAV_CMD_DO_SET_HOME,
        mav.MAV_CMD_DO_LAND_START,
        mav.MAV_CMD_DO_TRIGGER_CONTROL,
        mav.MAV_CMD_DO_DIGICAM_CONTROL,
        mav.MAV_CMD_DO_MOUNT_CONFIGURE,
        mav.MAV_CMD_DO_MOUNT_CONTROL,
        mav.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW,
        mav.MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE,
        mav.MAV_CMD_IMAGE_START_CAPTURE,
        mav.MAV_CMD_IMAGE_STOP_CAPTURE,
        mav.MAV_CMD_VIDEO_START_CAPTURE,
        mav.MAV_CMD_VIDEO_STOP_CAPTURE,
        mav.MAV_CMD_DO_CONTROL_VIDEO,
        mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST,
        mav.MAV_CMD_OBLIQUE_SURVEY,
        mav.MAV_CMD_DO_SET_CAM_TRIGG_INTERVAL,
        mav.MAV_CMD_SET_CAMERA_MODE,
        mav.MAV_CMD_DO_VTOL_TRANSITION,
        mav.MAV_CMD_NAV_DELAY,
        mav.MAV_CMD_NAV_RETURN_TO_LAUNCH,
        mav.MAV_CMD_DO_SET_ROI_WPNEXT_OFFSET,
        mav.MAV_CMD_DO_SET_ROI_NONE,
        mav.MAV_CMD_CONDITION_DELAY,
        mav.MAV_CMD_CONDITION_DISTANCE,
        mav.MAV_CMD_DO_SET_ACTUATOR,
    }
)
_ROI_COMMANDS = (mav.MAV_CMD_NAV_ROI, mav.MAV_CMD_DO_SET_ROI)
_FENCE_OR_RALLY = frozenset(
    {
        mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
        mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
        mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
        mav.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
        mav.MAV_CMD_NAV_RALLY_POINT,
    }
)


@dataclass(frozen=True)
class MissionItem:
    """One stored item; ``lat``/``lon`` in degrees, ``alt`` in metres (AMSL or relative, per frame)."""

    seq: int
    frame: int
    command: int
    autocontinue: int
    params: tuple[float, float, float, float]
    lat: float
    lon: float
    alt: float
    x_raw: int  # the raw x/y of the upload, for MAV_FRAME_MISSION items and the CRC
    y_raw: int
    current: int = 0

    @property
    def is_nav(self) -> bool:
        return self.frame != mav.MAV_FRAME_MISSION

    @property
    def alt_is_relative(self) -> bool:
        return self.frame in _GLOBAL_RELATIVE

    def alt_amsl(self, home_alt_amsl: float) -> float:
        return self.alt + home_alt_amsl if self.alt_is_relative else self.alt

    @property
    def download_frame(self) -> int:
        if not self.is_nav:
            return mav.MAV_FRAME_MISSION
        return (
            mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
            if self.alt_is_relative
            else mav.MAV_FRAME_GLOBAL_INT
        )


def check_item(
    seq: int,
    frame: int,
    command: int,
    params: tuple[float, float, float, float],
    x: float,
    y: float,
    z: float,
    autocontinue: int,
    current: int,
    int_mode: bool,
) -> tuple[int, MissionItem | None]:
    """PX4's verdict on one uploaded item: (MAV_MISSION_RESULT, item if accepted)."""
    if frame in _GLOBAL_AMSL + _GLOBAL_RELATIVE:
        if (
            frame in (mav.MAV_FRAME_GLOBAL_INT, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
            and not int_mode
        ):
            return mav.MAV_MISSION_UNSUPPORTED_FRAME, None
        if command in _ROI_COMMANDS:
            if int(params[0]) not in (mav.MAV_ROI_LOCATION, mav.MAV_ROI_NONE):
                return mav.MAV_MISSION_INVALID_PARAM1, None
        elif command not in NAV_COMMANDS and command not in _FENCE_OR_RALLY:
            return mav.MAV_MISSION_UNSUPPORTED, None
        lat, lon = (x * 1e-7, y * 1e-7) if int_mode else (x, y)
    elif frame == mav.MAV_FRAME_MISSION:
        if command in _ROI_COMMANDS:
            if int(params[0]) not in (mav.MAV_ROI_NONE, mav.MAV_ROI_WPNEXT, mav.MAV_ROI_WPINDEX):
                return mav.MAV_MISSION_INVALID_PARAM1, None
        elif command not in DO_COMMANDS:
            return mav.MAV_MISSION_UNSUPPORTED, None
        lat = lon = 0.0
    else:
        return mav.MAV_MISSION_UNSUPPORTED_FRAME, None
    if command in _FENCE_OR_RALLY:  # a geofence or rally item inside a mission: PX4's storage check
        return mav.MAV_MISSION_ERROR, None
    item = MissionItem(
        seq=seq,
        frame=frame,
        command=command,
        autocontinue=autocontinue,
        params=params,
        lat=lat,
        lon=lon,
        alt=z,
        x_raw=int(x),
        y_raw=int(y),
        current=current,
    )
    return mav.MAV_MISSION_ACCEPTED, item


def mission_crc32(items: list[MissionItem]) -> int:
    """The mission's opaque id (PX4 sends a CRC32 of the items in MISSION_ACK / MISSION_CURRENT)."""
    crc = 0
    for it in items:
        blob = repr(
            (it.frame, it.command, it.autocontinue, it.params, it.x_raw, it.y_raw, it.alt)
        ).encode()
        crc = zlib.crc32(blob, crc)
    return crc & 0xFFFFFFFF


@dataclass
class MissionStore:
    """The active mission: items, the current index, the last reached index."""

    items: tuple[MissionItem, ...] = ()
    current_seq: int = 0
    reached_seq: int = -1
    crc32: int = 0
    #: When the navigator has the mission (``ready``): PX4's reads a new upload from dataman
    #: and checks it asynchronously, and refuses mission mode meanwhile.
    ready_at_s: float = 0.0

    def replace_items(
        self, items: list[MissionItem], current_seq: int | None = None, ready_at_s: float = 0.0
    ) -> None:
        self.ready_at_s = ready_at_s
        self.items = tuple(replace(it, seq=i) for i, it in enumerate(items))
        self.crc32 = mission_crc32(list(self.items)) if items else 0
        self.current_seq = (
            current_seq if current_seq is not None and 0 <= current_seq < len(items) else 0
        )
        self.reached_seq = -1

    @property
    def count(self) -> int:
        return len(self.items)

    @property
    def valid(self) -> bool:
        return self.count > 0

    def ready(self, now_s: float) -> bool:
        """A mission the navigator has taken in and can fly now."""
        return self.valid and now_s >= self.ready_at_s
