"""PX4 navigation states and their MAVLink custom-mode encoding (``px4_custom_mode.h``).

``custom_mode = main_mode << 16 | sub_mode << 24``; the HEARTBEAT's base mode
carries MAV_MODE_FLAG_CUSTOM_MODE_ENABLED always, SAFETY_ARMED when armed, and
the AUTO/GUIDED/STABILIZE flags PX4 derives from the control mode. The one
encoder and decoder: the simulator sends with it, the tests read any PX4's
heartbeat with ``NavState.decode``.
"""

from __future__ import annotations

from enum import Enum

from pymavlink.dialects.v20 import common as mav


class MainMode:
    MANUAL = 1
    ALTCTL = 2
    POSCTL = 3
    AUTO = 4
    ACRO = 5
    OFFBOARD = 6
    STABILIZED = 7


class AutoSubMode:
    READY = 1
    TAKEOFF = 2
    LOITER = 3
    MISSION = 4
    RTL = 5
    LAND = 6
    PRECLAND = 9


class NavState(Enum):
    """The navigation states the simulator flies, with their (main, sub) custom mode."""

    MANUAL = (MainMode.MANUAL, 0)
    ALTCTL = (MainMode.ALTCTL, 0)
    POSCTL = (MainMode.POSCTL, 0)
    STABILIZED = (MainMode.STABILIZED, 0)
    OFFBOARD = (MainMode.OFFBOARD, 0)
    AUTO_TAKEOFF = (MainMode.AUTO, AutoSubMode.TAKEOFF)
    AUTO_LOITER = (MainMode.AUTO, AutoSubMode.LOITER)
    AUTO_MISSION = (MainMode.AUTO, AutoSubMode.MISSION)
    AUTO_RTL = (MainMode.AUTO, AutoSubMode.RTL)
    AUTO_LAND = (MainMode.AUTO, AutoSubMode.LAND)
    AUTO_PRECLAND = (MainMode.AUTO, AutoSubMode.PRECLAND)

    @property
    def custom_mode(self) -> int:
        main, sub = self.value
        return (main << 16) | (sub << 24)

    @classmethod
    def decode(cls, custom_mode: int) -> NavState | None:
        """A HEARTBEAT's custom mode as a navigation state; None for one the simulator does
        not fly. Only the AUTO modes have a sub mode."""
        main, sub = split_custom_mode(custom_mode)
        key = (main, sub if main == MainMode.AUTO else 0)
        return next((state for state in cls if state.value == key), None)

    @property
    def operator_name(self) -> str:
        """The mode as ground stations name it: AUTO_LOITER is Hold, the other AUTO modes
        go without the prefix."""
        return "HOLD" if self is NavState.AUTO_LOITER else self.name.removeprefix("AUTO_")

    @property
    def is_auto(self) -> bool:
        return self.value[0] == MainMode.AUTO

    @property
    def needs_position(self) -> bool:
        """Modes that cannot run (or arm) without a global position estimate."""
        return self.is_auto or self in (NavState.POSCTL, NavState.OFFBOARD)

    def base_mode(self, armed: bool) -> int:
        flags = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if armed:
            flags |= mav.MAV_MODE_FLAG_SAFETY_ARMED
        if self.is_auto:
            flags |= (
                mav.MAV_MODE_FLAG_AUTO_ENABLED
                | mav.MAV_MODE_FLAG_GUIDED_ENABLED
                | mav.MAV_MODE_FLAG_STABILIZE_ENABLED
            )
        elif self in (NavState.POSCTL, NavState.ALTCTL):
            flags |= mav.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | mav.MAV_MODE_FLAG_STABILIZE_ENABLED
            if self is NavState.POSCTL:
                flags |= mav.MAV_MODE_FLAG_GUIDED_ENABLED
        elif self in (NavState.MANUAL, NavState.STABILIZED):
            flags |= mav.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | mav.MAV_MODE_FLAG_STABILIZE_ENABLED
        return flags


def split_custom_mode(custom_mode: int) -> tuple[int, int]:
    """A HEARTBEAT's custom mode as PX4's (main mode, sub mode)."""
    return (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF


def nav_state_from_set_mode(base_mode: int, main: int, sub: int) -> NavState | None:
    """DO_SET_MODE (param1..3) to a navigation state, as Commander::handle_command; None: unsupported."""
    if not base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        if base_mode & mav.MAV_MODE_FLAG_AUTO_ENABLED:
            return NavState.AUTO_MISSION
        if base_mode & mav.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED:
            return (
                NavState.POSCTL if base_mode & mav.MAV_MODE_FLAG_GUIDED_ENABLED else NavState.MANUAL
            )
        return None
    if main == MainMode.AUTO:
        if sub == 0:
            return NavState.AUTO_MISSION
        for state in NavState:
            if state.value == (MainMode.AUTO, sub):
                return state
        return None
    simple = {
        MainMode.MANUAL: NavState.MANUAL,
        MainMode.ALTCTL: NavState.ALTCTL,
        MainMode.POSCTL: NavState.POSCTL,
        MainMode.STABILIZED: NavState.STABILIZED,
        MainMode.OFFBOARD: NavState.OFFBOARD,
    }
    return simple.get(main)
