"""PX4 parameters as PX4 1.15 keeps and sends them (``mavlink_parameters.cpp``).

Types are PX4's: floats travel as MAV_PARAM_TYPE_REAL32, integers as
MAV_PARAM_TYPE_INT32 whose four bytes are copied into PARAM_VALUE's float field
(PX4 advertises MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE), never cast.

What PX4 does with a PARAM_SET, seen on PX4 SITL 1.15 and in its source:

* unknown name, or a type that does not match the parameter: no answer at all
  (the client times out);
* a value outside the documented @min/@max: *stored* as sent (PX4's
  ``param_set`` does not range-check) and echoed back;
* a value that breaks a module's invariant (e.g. MPC_XY_CRUISE above
  MPC_XY_VEL_MAX): stored, echoed, then the module constrains it and PX4 sends
  the corrected PARAM_VALUE and a critical STATUSTEXT ("Cruise speed has been
  constrained by max speed"). ``ParamTable.set`` returns both.

Indexes follow PX4's sorted order, so PARAM_REQUEST_READ by index works.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from enum import IntEnum


class ParamType(IntEnum):
    INT32 = 6  # MAV_PARAM_TYPE_INT32
    REAL32 = 9  # MAV_PARAM_TYPE_REAL32


@dataclass(frozen=True)
class ParamDef:
    name: str
    type: ParamType
    default: float


def _f(name: str, default: float) -> ParamDef:
    return ParamDef(name, ParamType.REAL32, default)


def _i(name: str, default: int) -> ParamDef:
    return ParamDef(name, ParamType.INT32, default)


#: The PX4 parameters the simulator honours: PX4 1.15 defaults as a multicopter SITL
#: boots with them (rcS, rc.mc_defaults), unless noted.
PX4_PARAMS: tuple[ParamDef, ...] = (
    _f("BAT1_CAPACITY", 16000.0),  # the paper's pack (PX4 default -1: unknown)
    _i("BAT1_N_CELLS", 12),
    _f("BAT1_V_CHARGED", 4.05),
    _f("BAT1_V_EMPTY", 3.6),
    _f("BAT_CRIT_THR", 0.07),
    _f("BAT_EMERGEN_THR", 0.05),
    _f("BAT_LOW_THR", 0.15),
    _i("CBRK_SUPPLY_CHK", 0),
    _i("COM_ARM_WO_GPS", 1),
    _f("COM_DISARM_LAND", 2.0),
    _f("COM_DISARM_PRFLT", 10.0),
    _f("COM_FAIL_ACT_T", 5.0),
    _i("COM_DL_LOSS_T", 10),
    _i("COM_HOME_EN", 1),
    _i("COM_LOW_BAT_ACT", 2),  # PX4 SITL rcS: land on critical
    _i("COM_OBL_RC_ACT", 0),
    _f("COM_OF_LOSS_T", 1.0),
    _i("COM_POSCTL_NAVL", 0),
    _i("COM_RC_IN_MODE", 1),  # PX4 SITL rcS
    _f("COM_SPOOLUP_TIME", 1.0),
    _i("COM_TAKEOFF_ACT", 0),
    _i("GF_ACTION", 2),
    _f("GF_MAX_HOR_DIST", 0.0),
    _f("GF_MAX_VER_DIST", 0.0),
    _i("GF_SOURCE", 0),
    _i("MAV_COMP_ID", 1),
    _i("MAV_SYS_ID", 1),
    _i("MAV_TYPE", 13),  # MAV_TYPE_HEXAROTOR
    _i("MIS_MNT_YAW_CTL", 0),
    _f("MIS_TAKEOFF_ALT", 2.5),
    _f("MIS_YAW_TMT", -1.0),
    _f("MPC_ACC_DOWN_MAX", 3.0),
    _f("MPC_ACC_HOR", 3.0),
    _f("MPC_ACC_HOR_MAX", 5.0),
    _f("MPC_ACC_UP_MAX", 4.0),
    _f("MPC_JERK_AUTO", 4.0),
    _f("MPC_LAND_ALT1", 10.0),
    _f("MPC_LAND_ALT2", 5.0),
    _f("MPC_LAND_ALT3", 1.0),
    _f("MPC_LAND_CRWL", 0.3),
    _f("MPC_LAND_SPEED", 0.7),
    _f("MPC_THR_HOVER", 0.5),
    _f("MPC_TILTMAX_AIR", 45.0),
    _f("MPC_TILTMAX_LND", 12.0),
    _f("MPC_TKO_SPEED", 1.5),
    _f("MPC_VEL_MANUAL", 10.0),
    _f("MPC_XY_CRUISE", 5.0),
    _f("MPC_XY_P", 0.95),
    _f("MPC_XY_VEL_D_ACC", 0.2),
    _f("MPC_XY_VEL_I_ACC", 0.4),
    _f("MPC_XY_VEL_MAX", 12.0),
    _f("MPC_XY_VEL_P_ACC", 1.8),
    _f("MPC_YAWRAUTO_MAX", 45.0),
    _f("MPC_Z_P", 1.0),
    _f("MPC_Z_VEL_D_ACC", 0.0),
    _f("MPC_Z_VEL_I_ACC", 2.0),
    _f("MPC_Z_VEL_MAX_DN", 1.5),
    _f("MPC_Z_VEL_MAX_UP", 3.0),
    _f("MPC_Z_VEL_P_ACC", 4.0),
    _f("MPC_Z_V_AUTO_DN", 1.5),
    _f("MPC_Z_V_AUTO_UP", 3.0),
    _f("NAV_ACC_RAD", 2.0),  # rc.mc_defaults
    _i("NAV_DLL_ACT", 0),
    _f("NAV_LOITER_RAD", 80.0),  # a fixed-wing parameter, but the navigator's loiter test reads it
    _f("NAV_MC_ALT_RAD", 0.8),
    _i("NAV_RCL_ACT", 2),
    _i("PD_GRIPPER_EN", 1),  # the cargo box's release (PX4 default 0: no gripper)
    _f("PD_GRIPPER_TO", 3.0),
    _i("PD_GRIPPER_TYPE", 0),
    _i("RTL_CONE_ANG", 45),
    _f("RTL_DESCEND_ALT", 10.0),  # rc.mc_defaults
    _f("RTL_LAND_DELAY", 0.0),
    _f("RTL_MIN_DIST", 10.0),
    _f("RTL_RETURN_ALT", 30.0),  # rc.mc_defaults
    _i("RTL_TYPE", 0),
    _i("SYS_AUTOSTART", 6001),  # generic hexarotor x
    _i("SYS_HITL", 0),
)

#: (parameter, limit, message): PX4 modules' invariants, checked after every change
#: (MulticopterPositionControl::parameters_update).
_UPPER_BOUNDS = (
    ("MPC_XY_CRUISE", "MPC_XY_VEL_MAX", "Cruise speed has been constrained by max speed"),
    ("MPC_VEL_MANUAL", "MPC_XY_VEL_MAX", "Manual speed has been constrained by max speed"),
    ("MPC_Z_V_AUTO_UP", "MPC_Z_VEL_MAX_UP", "Ascent speed has been constrained by max speed"),
    ("MPC_Z_V_AUTO_DN", "MPC_Z_VEL_MAX_DN", "Descent speed has been constrained by max speed"),
    ("MPC_TILTMAX_LND", "MPC_TILTMAX_AIR", "Land tilt has been constrained by max tilt"),
)
_MAX_SAFE_TILT_DEG = 89.0


def float32(value: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


def encode_value(value: float, ptype: ParamType) -> float:
    """The PARAM_VALUE float field: REAL32 as is, INT32 byte-wise."""
    if ptype is ParamType.INT32:
        return float(struct.unpack("<f", struct.pack("<i", int(value)))[0])
    return float32(value)


def decode_value(wire: float, ptype: ParamType) -> float:
    if ptype is ParamType.INT32:
        return float(struct.unpack("<i", struct.pack("<f", wire))[0])
    return float32(wire)


@dataclass(frozen=True)
class ParamUpdate:
    """What a PARAM_SET produced: (name, value) to echo in order, and warnings to send."""

    echoes: tuple[tuple[str, float], ...]
    warnings: tuple[str, ...]


class ParamTable:
    def __init__(self, overrides: dict[str, float] | None = None) -> None:
        self._defs = {p.name: p for p in sorted(PX4_PARAMS, key=lambda p: p.name)}
        self._names = list(self._defs)
        self._values = {name: float32(p.default) for name, p in self._defs.items()}
        for name, value in (overrides or {}).items():
            if name not in self._defs:
                raise ValueError(f"unknown PX4 parameter {name!r}")
            self._values[name] = self._coerce(name, value)
        self.version = 0  # bumped on every change, so users re-read what they cache

    def __len__(self) -> int:
        return len(self._names)

    def __getitem__(self, name: str) -> float:
        return self._values[name]

    def get(self, name: str, default: float) -> float:
        return self._values.get(name, default)

    def __contains__(self, name: object) -> bool:
        return name in self._values

    def as_dict(self) -> dict[str, float]:
        return dict(self._values)

    def type_of(self, name: str) -> ParamType:
        return self._defs[name].type

    def index_of(self, name: str) -> int:
        return self._names.index(name)

    def name_at(self, index: int) -> str | None:
        return self._names[index] if 0 <= index < len(self._names) else None

    def _coerce(self, name: str, value: float) -> float:
        return float(int(value)) if self._defs[name].type is ParamType.INT32 else float32(value)

    def set(self, name: str, wire_value: float, wire_type: int) -> ParamUpdate | None:
        """Apply a PARAM_SET; None when PX4 would stay silent (unknown name, type mismatch)."""
        definition = self._defs.get(name)
        if definition is None or int(wire_type) != int(definition.type):
            return None
        self._values[name] = decode_value(wire_value, definition.type)
        echoes = [(name, self._values[name])]
        warnings = []
        if self._values["MPC_TILTMAX_AIR"] > _MAX_SAFE_TILT_DEG:
            self._values["MPC_TILTMAX_AIR"] = _MAX_SAFE_TILT_DEG
            echoes.append(("MPC_TILTMAX_AIR", _MAX_SAFE_TILT_DEG))
            warnings.append("Tilt constrained to safe value")
        for param, limit, message in _UPPER_BOUNDS:
            if self._values[param] > self._values[limit]:
                self._values[param] = self._values[limit]
                echoes.append((param, self._values[param]))
                warnings.append(message)
        self.version += 1
        return ParamUpdate(tuple(echoes), tuple(warnings))

    def set_local(self, name: str, value: float) -> None:
        """A change made on board (not over MAVLink)."""
        self._values[name] = self._coerce(name, value)
        self.version += 1
