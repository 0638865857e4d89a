"""The MAVLink mission protocol on one link, as PX4's ``MavlinkMissionManager``.

Upload: MISSION_COUNT -> MISSION_REQUEST_INT for each seq (re-requested after
250 ms, abandoned after 5 s) -> MISSION_ACK. Each item is checked on arrival
(``autopilot.mission.check_item``); a refused item ends the transfer with its
error and the stored mission stays as it was. COUNT 0 or MISSION_CLEAR_ALL
clears. Download: MISSION_REQUEST_LIST -> MISSION_COUNT, MISSION_REQUEST(_INT)
-> MISSION_ITEM_INT, ending with the client's MISSION_ACK. MISSION_SET_CURRENT
moves the current item. Geofence and rally transfers are stored and served
back the same way; a fence is checked item by item as PX4 does and, once complete, becomes
the vehicle's geofence (``autopilot.geofence``), armed or not. Fence and rally transfers hold at most
PX4's dataman capacity (64 and 32 items).

``tick`` sends MISSION_CURRENT on change and at 1 Hz, and MISSION_ITEM_REACHED
on change and again at 1 Hz up to 10 times (PX4 repeats it; a client may miss one).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mav

from drone_agent.sim.autopilot.geofence import MAX_ITEMS as STORED_MAX_ITEMS
from drone_agent.sim.autopilot.geofence import check_fence_item
from drone_agent.sim.autopilot.mission import MissionItem, check_item

if TYPE_CHECKING:
    from drone_agent.sim.mavlink.link import MavlinkLink
    from drone_agent.sim.vehicle import SimVehicle

RETRY_S = 0.25
TIMEOUT_S = 5.0
#: After an upload's ACK, the time until PX4's navigator has the mission (on PX4 SITL SIH
#: mission_result turned valid 0.1-0.2 s after it; mission mode was refused until then).
MISSION_LOAD_S = 0.2
MAX_ITEMS = 500
_REPEAT_REACHED = 10


class MissionProtocol:
    def __init__(self, vehicle: SimVehicle, link: MavlinkLink) -> None:
        self.v = vehicle
        self.link = link
        self.other_types: dict[int, list[MissionItem]] = {mav.MAV_MISSION_TYPE_RALLY: []}
        self._state = "idle"
        self._type = mav.MAV_MISSION_TYPE_MISSION
        self._partner = (0, 0)
        self._count = 0
        self._seq = 0
        self._items: list[MissionItem] = []
        self._current: int | None = None
        self._last_sent_s = 0.0
        self._last_recv_s = 0.0
        self._int_mode = True
        self._sent_current: tuple[int, int] | None = None
        self._sent_reached = -1
        self._reached_repeats = 0
        self._next_slow_s = 0.0

    def _send(self, msg: mav.MAVLink_message) -> None:
        self.link.send(msg)

    def _ack(self, result: int, mission_type: int | None = None) -> None:
        t = self._type if mission_type is None else mission_type
        self._send(mav.MAVLink_mission_ack_message(self._partner[0], self._partner[1], result, t))

    def _stored(self, mission_type: int) -> list[MissionItem]:
        if mission_type == mav.MAV_MISSION_TYPE_MISSION:
            return list(self.v.store.items)
        if mission_type == mav.MAV_MISSION_TYPE_FENCE:
            return list(self.v.geofence.items)
        return self.other_types.get(mission_type, [])

    # ----------------------------------------------------------------- incoming

    def handle(self, msg: mav.MAVLink_message) -> None:
        t = msg.get_type()
        if getattr(msg, "target_system", self.v.params["MAV_SYS_ID"]) not in (
            0,
            int(self.v.params["MAV_SYS_ID"]),
        ):
            return
        now = self.v.time_s
        source = (msg.get_srcSystem(), msg.get_srcComponent())
        if t == "MISSION_COUNT":
            self._on_count(msg, source, now)
        elif t in ("MISSION_ITEM", "MISSION_ITEM_INT"):
            self._on_item(msg, t == "MISSION_ITEM_INT", now)
        elif t == "MISSION_REQUEST_LIST":
            self._type, self._partner = msg.mission_type, source
            items = self._stored(msg.mission_type)
            self._state = "sendlist" if items else "idle"
            self._last_recv_s = now
            self._send(
                mav.MAVLink_mission_count_message(
                    source[0], source[1], len(items), msg.mission_type
                )
            )
        elif t in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            self._on_request(msg, t == "MISSION_REQUEST_INT", source, now)
        elif t == "MISSION_ACK":
            if self._state == "sendlist":
                self._state = "idle"
        elif t == "MISSION_CLEAR_ALL":
            self._on_clear(msg, source)
        elif t == "MISSION_SET_CURRENT":
            self._set_current(msg.seq)

    def _on_count(self, msg: mav.MAVLink_message, source: tuple[int, int], now: float) -> None:
        if self._state == "getlist" and self._seq == 0 and source == self._partner:
            self._request(self._seq, now)  # our first request was lost
            return
        if self._state != "idle":
            self._send(
                mav.MAVLink_statustext_message(
                    mav.MAV_SEVERITY_CRITICAL, b"WPM: IGN MISSION_COUNT: Busy"
                )
            )
            self._partner = source
            self._ack(mav.MAV_MISSION_ERROR, msg.mission_type)
            return
        self._type, self._partner, self._last_recv_s = msg.mission_type, source, now
        if msg.mission_type not in (
            mav.MAV_MISSION_TYPE_MISSION,
            mav.MAV_MISSION_TYPE_FENCE,
            mav.MAV_MISSION_TYPE_RALLY,
        ):
            self._ack(mav.MAV_MISSION_INVALID)
            return
        if msg.count > STORED_MAX_ITEMS.get(msg.mission_type, MAX_ITEMS):
            self._ack(mav.MAV_MISSION_NO_SPACE)
            return
        if msg.count == 0:
            self._replace([], None)
            self._ack(mav.MAV_MISSION_ACCEPTED)
            return
        self._state, self._count, self._seq, self._items, self._current = (
            "getlist",
            msg.count,
            0,
            [],
            None,
        )
        self._request(0, now)

    def _request(self, seq: int, now: float) -> None:
        self._last_sent_s = now
        self._send(
            mav.MAVLink_mission_request_int_message(
                self._partner[0], self._partner[1], seq, self._type
            )
        )

    def _on_item(self, msg: mav.MAVLink_message, int_msg: bool, now: float) -> None:
        if msg.mission_type != self._type and self._state == "getlist":
            self._ack(mav.MAV_MISSION_ERROR)
            return
        if self._state != "getlist":
            if self._state == "idle" and self._seq == msg.seq + 1:
                self._ack(mav.MAV_MISSION_ACCEPTED)  # the client missed our final ack
            else:
                self._send(
                    mav.MAVLink_statustext_message(
                        mav.MAV_SEVERITY_CRITICAL, b"IGN MISSION_ITEM: No transfer"
                    )
                )
                self._ack(mav.MAV_MISSION_ERROR)
            return
        if msg.seq != self._seq:
            return  # PX4 ignores an unexpected sequence number and re-requests on its timer
        self._last_recv_s = now
        self._int_mode = int_msg or msg.frame in (
            mav.MAV_FRAME_GLOBAL_INT,
            mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        )
        params = (float(msg.param1), float(msg.param2), float(msg.param3), float(msg.param4))
        if self._type == mav.MAV_MISSION_TYPE_FENCE:
            result, item = check_fence_item(
                msg.seq, msg.frame, msg.command, params, msg.x, msg.y, float(msg.z), self._int_mode
            )
        else:
            result, item = check_item(
                msg.seq,
                msg.frame,
                msg.command,
                params,
                msg.x,
                msg.y,
                float(msg.z),
                msg.autocontinue,
                msg.current,
                self._int_mode,
            )
        if item is None:
            self._send(
                mav.MAVLink_statustext_message(
                    mav.MAV_SEVERITY_CRITICAL, b"IGN MISSION_ITEM: Invalid item"
                )
            )
            self._ack(result)
            self._state = "idle"
            return
        self._items.append(item)
        if msg.current:
            self._current = msg.seq
        self._seq += 1
        if self._seq < self._count:
            self._request(self._seq, now)
            return
        self._state = "idle"
        self._replace(self._items, self._current, ready_at_s=now + MISSION_LOAD_S)
        self._ack(mav.MAV_MISSION_ACCEPTED)

    def _replace(
        self, items: list[MissionItem], current: int | None, ready_at_s: float = 0.0
    ) -> None:
        if self._type == mav.MAV_MISSION_TYPE_MISSION:
            if [(*_key(i),) for i in items] != [(*_key(i),) for i in self.v.store.items]:
                self.v.store.replace_items(items, current, ready_at_s)
                self.v.nav.mission.finished = False
                self.v.nav.mission.cruise_m_s = None
                self.v.nav.mission.restart_item()
        elif self._type == mav.MAV_MISSION_TYPE_FENCE:
            # The vehicle's, whichever link uploaded it; loaded at once, in flight too.
            self.v.geofence.replace(items, self.v.context())
        else:
            self.other_types[self._type] = items

    def _on_request(
        self, msg: mav.MAVLink_message, int_req: bool, source: tuple[int, int], now: float
    ) -> None:
        if self._state != "sendlist" or msg.mission_type != self._type:
            return  # PX4 silently ignores requests outside a transfer
        items = self._stored(self._type)
        if not 0 <= msg.seq < len(items):
            self._state = "idle"
            self._ack(mav.MAV_MISSION_ERROR)
            return
        self._last_recv_s = now
        it = items[msg.seq]
        current = (
            1
            if self._type == mav.MAV_MISSION_TYPE_MISSION and msg.seq == self.v.store.current_seq
            else 0
        )
        frame = it.download_frame
        x, y = (
            (int(round(it.lat * 1e7)), int(round(it.lon * 1e7)))
            if it.is_nav
            else (it.x_raw, it.y_raw)
        )
        if int_req:
            out = mav.MAVLink_mission_item_int_message(
                source[0],
                source[1],
                msg.seq,
                frame,
                it.command,
                current,
                it.autocontinue,
                *it.params,
                x,
                y,
                it.alt,
                self._type,
            )
        else:
            fx, fy = (it.lat, it.lon) if it.is_nav else (float(it.x_raw), float(it.y_raw))
            legacy_frame = {
                mav.MAV_FRAME_GLOBAL_INT: mav.MAV_FRAME_GLOBAL,
                mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: mav.MAV_FRAME_GLOBAL_RELATIVE_ALT,
            }
            out = mav.MAVLink_mission_item_message(
                source[0],
                source[1],
                msg.seq,
                legacy_frame.get(frame, frame),
                it.command,
                current,
                it.autocontinue,
                *it.params,
                fx,
                fy,
                it.alt,
                self._type,
            )
        self._send(out)

    def _on_clear(self, msg: mav.MAVLink_message, source: tuple[int, int]) -> None:
        if self._state != "idle":
            return
        self._partner, self._type = source, msg.mission_type
        types = (
            (mav.MAV_MISSION_TYPE_MISSION, mav.MAV_MISSION_TYPE_FENCE, mav.MAV_MISSION_TYPE_RALLY)
            if msg.mission_type == mav.MAV_MISSION_TYPE_ALL
            else (msg.mission_type,)
        )
        for t in types:
            self._type = t
            self._replace([], None)
        self._type = msg.mission_type
        self._ack(mav.MAV_MISSION_ACCEPTED)

    def _set_current(self, seq: int) -> None:
        store = self.v.store
        if 0 <= seq < store.count:
            store.current_seq = seq
            self.v.nav.mission.finished = False
            self.v.nav.mission.restart_item()
        else:
            self._send(
                mav.MAVLink_statustext_message(
                    mav.MAV_SEVERITY_CRITICAL, b"WPM: MISSION_SET_CURRENT seq out of bounds"
                )
            )

    # ----------------------------------------------------------------- periodic

    def tick(self, now: float) -> None:
        if self._state == "getlist":
            if now - self._last_recv_s > TIMEOUT_S:
                self._state = "idle"
                self._ack(mav.MAV_MISSION_OPERATION_CANCELLED)
            elif now - self._last_sent_s > RETRY_S:
                self._request(self._seq, now)
        elif self._state == "sendlist" and now - self._last_recv_s > TIMEOUT_S:
            self._state = "idle"
        store = self.v.store
        key = (store.current_seq, store.count)
        slow = now >= self._next_slow_s
        if key != self._sent_current or slow:
            self._send(
                mav.MAVLink_mission_current_message(store.current_seq, store.count or 65535, 0, 0)
            )
            self._sent_current = key
        if store.reached_seq != self._sent_reached:
            self._sent_reached, self._reached_repeats = store.reached_seq, 0
            if store.reached_seq >= 0:
                self._send(mav.MAVLink_mission_item_reached_message(store.reached_seq))
        elif (
            slow
            and store.valid
            and store.reached_seq >= 0
            and self._reached_repeats < _REPEAT_REACHED
        ):
            self._reached_repeats += 1
            self._send(mav.MAVLink_mission_item_reached_message(store.reached_seq))
        if slow:
            self._next_slow_s = now + 1.0


def _key(item: MissionItem) -> tuple[object, ...]:
    return (
        item.frame,
        item.command,
        item.params,
        item.lat,
        item.lon,
        item.alt,
        item.x_raw,
        item.y_raw,
    )
