"""The cargo box's release: PX4's payload_deliverer with a servo gripper and no feedback sensor.

DO_GRIPPER (param2: 0 release, 1 grab) is acknowledged IN_PROGRESS at once and
ACCEPTED after PD_GRIPPER_TO seconds (the time PX4 assumes the servo needs);
a gripper already in the asked state answers ACCEPTED at once; the same
action while it is under way is TEMPORARILY_REJECTED; the other action
cancels it (CANCELLED to the first requester); any other action is DENIED.
With PD_GRIPPER_EN = 0 PX4 runs no payload deliverer and nobody answers.
The parcel leaves the box when the servo opens (``on_release``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mav

from drone_agent.sim.autopilot.params import ParamTable

RELEASE = mav.GRIPPER_ACTION_RELEASE
GRAB = mav.GRIPPER_ACTION_GRAB


@dataclass(frozen=True)
class Ack:
    command: int
    result: int
    target_system: int
    target_component: int
    progress: int = 0


class Gripper:
    def __init__(self, params: ParamTable, on_release: Callable[[], None]) -> None:
        self.params = params
        self.on_release = on_release
        self.closed = True  # the parcel is in the box
        self._action: int | None = None
        self._requester: tuple[int, int] = (0, 0)
        self._started_s = 0.0

    @property
    def enabled(self) -> bool:
        return self.params["PD_GRIPPER_EN"] == 1

    @property
    def busy(self) -> bool:
        return self._action is not None

    def command(self, now_s: float, action: int, source: tuple[int, int]) -> list[Ack]:
        """Handle DO_GRIPPER from ``source`` (system, component); (0, 0) is the mission itself."""
        if not self.enabled:
            return []
        cmd = mav.MAV_CMD_DO_GRIPPER
        acks: list[Ack] = []
        if self._action is not None:
            if action == self._action:
                return [Ack(cmd, mav.MAV_RESULT_TEMPORARILY_REJECTED, *source)]
            acks.append(Ack(cmd, mav.MAV_RESULT_CANCELLED, *self._requester))
            self._action = None
        if (action == GRAB and self.closed) or (action == RELEASE and not self.closed):
            return [*acks, Ack(cmd, mav.MAV_RESULT_ACCEPTED, *source)]
        if action not in (GRAB, RELEASE):
            return [*acks, Ack(cmd, mav.MAV_RESULT_DENIED, *source)]
        self._action, self._requester, self._started_s = action, source, now_s
        if action == RELEASE:
            self.closed = False
            self.on_release()
        return [*acks, Ack(cmd, mav.MAV_RESULT_IN_PROGRESS, *source, progress=255)]

    def step(self, now_s: float) -> list[Ack]:
        if self._action is None or now_s - self._started_s < self.params["PD_GRIPPER_TO"]:
            return []
        if self._action == GRAB:
            self.closed = True
        self._action = None
        return [Ack(mav.MAV_CMD_DO_GRIPPER, mav.MAV_RESULT_ACCEPTED, *self._requester)]
