"""A lossy MAVLink link: a UDP relay between an autopilot and its client that loses the
autopilot's answers (COMMAND_ACK) to one command, as a saturated companion computer's full
socket buffer or a radio's burst of loss does."""

from __future__ import annotations

import select
import socket
import threading

from pymavlink.dialects.v20 import common as mav


class AckLosingRelay(threading.Thread):
    """Relays datagrams between the autopilot (sending to ``port``) and a client listening on
    ``client_port``; of the autopilot's COMMAND_ACKs for ``command``, after the first ``skip``
    the next ``lose`` are lost (all of them when None). ``sent`` counts the client's sends of
    the command."""

    def __init__(self, client_port: int, command: int, lose: int | None = 0) -> None:
        super().__init__(daemon=True, name="ack-losing-relay")
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind(("127.0.0.1", 0))
        self.port: int = self._sock.getsockname()[1]
        self._client = ("127.0.0.1", client_port)
        self._autopilot: tuple[str, int] | None = None
        self._command, self._lose, self._skip = command, lose, 0
        self._parser = mav.MAVLink(None)
        self._stopping = threading.Event()
        self.lost = self.sent = self.answers = 0

    def run(self) -> None:
        while not self._stopping.is_set():
            ready, _, _ = select.select([self._sock], [], [], 0.1)
            if not ready:
                continue
            data, source = self._sock.recvfrom(65535)
            if source == self._client:
                self.sent += self._count(data, ("COMMAND_LONG", "COMMAND_INT"))
                if self._autopilot is not None:
                    self._sock.sendto(data, self._autopilot)
                continue
            self._autopilot = source
            if self._count(data, ("COMMAND_ACK",)) and (
                self._lose is None or self.lost < self._lose
            ):
                self.lost += 1
                continue
            self._sock.sendto(data, self._client)

    def _count(self, data: bytes, types: tuple[str, ...]) -> int:
        try:
            messages = self._parser.parse_buffer(data) or []
        except mav.MAVError:
            return 0
        return sum(
            1
            for m in messages
            if m.get_type() in types and getattr(m, "command", None) == self._command
        )

    def set_losses(self, lose: int | None, skip: int = 0) -> None:
        """From now on pass ``skip`` answers to the command, then lose ``lose`` (None: all)."""
        self._lose, self._skip = lose, skip
        self.lost = self.sent = self.answers = 0

    def stop(self) -> None:
        self._stopping.set()
        self.join(timeout=2)
        self._sock.close()
