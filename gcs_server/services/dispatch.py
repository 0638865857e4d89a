"""The seam between recording a command and sending it to the vehicle.

``services.commands`` stores every command as PENDING, commits, and then hands
it to the Runtime's ``CommandDispatcher``: the agent link's
(``gcs_server.link``), which closes commands with the agent's result or a
timeout. The GCS never pretends a command was carried out.
"""

from __future__ import annotations

from typing import Protocol

from ..models import CommandRecord, Delivery


class CommandDispatcher(Protocol):
    async def dispatch(self, command: CommandRecord, delivery: Delivery) -> None:
        """Send ``command`` (already committed as PENDING) for ``delivery`` to its vehicle.

        ``delivery`` has its points, parcel and vehicle loaded. Problems reaching
        the vehicle are recorded on the command (failed / timed out), not raised.
        """
        ...
