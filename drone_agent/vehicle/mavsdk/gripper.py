"""The gripper over raw MAVLink: MAV_CMD_DO_GRIPPER as a COMMAND_LONG, its answers read from
the COMMAND_ACK stream.

PX4's payload deliverer answers IN_PROGRESS at once and ACCEPTED when the servo has had its
time (PD_GRIPPER_TO). MAVSDK's gripper plugin returns on the first answer and then crashes on
the second (a callback after its sync call returned), hence no plugin here.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
from collections.abc import Callable
from typing import Any

from mavsdk.plugins.mavlink_direct import MavlinkDirect, MavlinkMessage

from ..base import Result

MAV_CMD_DO_GRIPPER = 211
MAV_RESULT_ACCEPTED = 0
MAV_RESULT_TEMPORARILY_REJECTED = 1
MAV_RESULT_IN_PROGRESS = 5
GRIPPER_SENDS = 3  # the command protocol's retransmissions when no answer comes
GRIPPER_RESEND_S = 1.5
#: Wait this long after IN_PROGRESS for the final answer before sending again: PX4 answers
#: once PD_GRIPPER_TO (1 s by default, 3 s on the simulator) has passed.
GRIPPER_FINAL_S = 5.0


class Gripper:
    def __init__(
        self,
        direct: MavlinkDirect,
        target_system: int,
        connected: Callable[[], bool],
        release_timeout_s: float,
    ) -> None:
        self._direct = direct
        self._target = target_system
        self._connected = connected
        self._release_timeout_s = release_timeout_s
        #: The acknowledgements of the release in progress; None while none is.
        self._acks: asyncio.Queue[dict[str, Any]] | None = None
        loop = asyncio.get_running_loop()

        def on_ack(message: Any, _user_data: Any) -> None:  # MAVSDK's thread
            loop.call_soon_threadsafe(self._queue_ack, message.fields_json)

        self._ack_handle: Any = direct.subscribe_message("COMMAND_ACK", on_ack)

    def _queue_ack(self, fields_json: str) -> None:
        if self._acks is not None:
            with contextlib.suppress(ValueError):
                self._acks.put_nowait(json.loads(fields_json))

    async def release(self, instance: int) -> Result:
        """Release; ``ok`` only on the autopilot's final ACCEPTED."""
        if not self._connected():
            return Result.failure("gripper release: autopilot not connected")
        loop = asyncio.get_running_loop()
        acks: asyncio.Queue[dict[str, Any]] = asyncio.Queue()
        self._acks = acks
        deadline = loop.time() + self._release_timeout_s
        try:
            for confirmation in range(GRIPPER_SENDS):
                await self._send_command(instance, confirmation)
                last = confirmation == GRIPPER_SENDS - 1
                answer_by = deadline if last else loop.time() + GRIPPER_RESEND_S
                while (wait := min(deadline, answer_by) - loop.time()) > 0:
                    try:
                        async with asyncio.timeout(wait):
                            ack = await acks.get()
                    except TimeoutError:
                        break
                    if ack.get("command") != MAV_CMD_DO_GRIPPER:
                        continue
                    result = ack.get("result")
                    if result == MAV_RESULT_ACCEPTED:
                        return Result.success("gripper acknowledged the release")
                    # A send again while the first is still under way is "temporarily rejected".
                    under_way = result == MAV_RESULT_IN_PROGRESS or (
                        result == MAV_RESULT_TEMPORARILY_REJECTED and confirmation > 0
                    )
                    if not under_way:
                        return Result.failure(f"gripper release refused (MAV_RESULT {result})")
                    # The final answer comes once the servo has had its time, sent once; if it
                    # is lost, the next send is answered at once.
                    if not last:
                        answer_by = loop.time() + GRIPPER_FINAL_S
                if loop.time() >= deadline:
                    break
            return Result.failure(
                f"gripper release not acknowledged within {self._release_timeout_s:.0f} s"
            )
        finally:
            self._acks = None

    async def _send_command(self, instance: int, confirmation: int) -> None:
        target = self._target
        fields: dict[str, float] = {
            "target_system": target,
            "target_component": 1,
            "command": MAV_CMD_DO_GRIPPER,
            "confirmation": confirmation,
        }
        fields.update({f"param{i}": 0.0 for i in range(1, 8)})
        fields["param1"] = float(instance)  # param2 = 0: GRIPPER_ACTION_RELEASE
        message = MavlinkMessage(
            message_name="COMMAND_LONG",
            system_id=0,
            component_id=0,
            target_system_id=target,
            target_component_id=1,
            fields_json=json.dumps(fields),
        )
        await asyncio.get_running_loop().run_in_executor(
            None, lambda: self._direct.send_message(message)
        )

    def close(self) -> None:
        if self._ack_handle is not None:
            self._direct.unsubscribe_message(self._ack_handle)
            self._ack_handle = None
