"""One PX4 MAVLink instance on UDP: a local port, a remote port, a partner, a parser.

As PX4 SITL's ``mavlink start -u LOCAL -o REMOTE``: until something arrives the
link sends to 127.0.0.1:REMOTE; the first peer that sends locks in as the
partner (``mavlink_receiver.cpp``) and gets everything afterwards; packets from
anyone are still parsed and handled. Bytes that are not MAVLink, bad CRCs and
messages this dialect does not know are dropped, never raised.

PX4 SITL instance ``i``: GCS link local 18570+i -> remote 14550 (mode Normal);
API/offboard link local 14580+i -> remote 14540+i (mode Onboard).
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from dataclasses import dataclass
from typing import cast

import structlog
from pymavlink.dialects.v20 import common as mav

log = structlog.get_logger(__name__)

Address = tuple[str, int]


@dataclass(frozen=True)
class LinkConfig:
    name: str
    local_port: int
    remote_port: int
    mode: str  # "onboard" | "normal": which default stream rates (mavlink_main.cpp)
    host: str = "127.0.0.1"  # PX4 SITL without MAV_x_BROADCAST: localhost only


class MavlinkLink(asyncio.DatagramProtocol):
    def __init__(
        self,
        config: LinkConfig,
        system_id: int,
        on_message: Callable[[MavlinkLink, mav.MAVLink_message], None],
    ) -> None:
        self.config = config
        self.on_message = on_message
        self.partner: Address = ("127.0.0.1", config.remote_port)
        self.partner_locked = False
        self._transport: asyncio.DatagramTransport | None = None
        self.mav = mav.MAVLink(None, srcSystem=system_id, srcComponent=mav.MAV_COMP_ID_AUTOPILOT1)
        self.mav.robust_parsing = True
        self._parser = mav.MAVLink(None)
        self._parser.robust_parsing = True
        self.received = 0
        self.dropped = 0

    async def open(self) -> None:
        loop = asyncio.get_running_loop()
        await loop.create_datagram_endpoint(
            lambda: self, local_addr=(self.config.host, self.config.local_port)
        )

    @property
    def local_port(self) -> int:
        assert self._transport is not None
        return int(self._transport.get_extra_info("sockname")[1])

    def close(self) -> None:
        if self._transport is not None:
            self._transport.close()
            self._transport = None

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self._transport = cast(asyncio.DatagramTransport, transport)

    def error_received(self, exc: Exception) -> None:
        # ICMP port unreachable while nobody listens on the remote port: normal for SITL.
        pass

    def datagram_received(self, data: bytes, addr: Address) -> None:
        if not self.partner_locked:
            self.partner, self.partner_locked = (addr[0], addr[1]), True
            log.info("mavlink partner", link=self.config.name, partner=f"{addr[0]}:{addr[1]}")
        try:
            messages = self._parser.parse_buffer(data) or []
        except Exception:  # noqa: BLE001 - malformed input must never take the vehicle down
            self.dropped += 1
            return
        for msg in messages:
            if msg.get_type() == "BAD_DATA":
                self.dropped += 1
                continue
            self.received += 1
            try:
                self.on_message(self, msg)
            except Exception as exc:  # noqa: BLE001 - a handler bug on odd input must not crash the link
                self.dropped += 1
                log.error(
                    "mavlink handler failed",
                    link=self.config.name,
                    msg=msg.get_type(),
                    error=repr(exc),
                )

    def send(self, msg: mav.MAVLink_message) -> None:
        if self._transport is None:
            return
        try:
            self._transport.sendto(msg.pack(self.mav), self.partner)
        except OSError:
            pass
