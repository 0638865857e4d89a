"""The seam between recording what a vehicle is to be told and sending it.

``services.commands`` stores every command as PENDING, commits, and then hands
it to the Runtime's ``CommandDispatcher``: the agent link's
(``gcs_server.link``), which closes commands with the agent's result or a
timeout. The GCS never pretends a command was carried out. A zone write that
changes the fence of deliveries in flight (``services.fence_updates``) stores
each new fence, commits, and hands the changes over the same way.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from ..models import CommandRecord, Delivery, DeliveryEvent


@dataclass(frozen=True, slots=True)
class FenceChange:
    """What a zone write did to one delivery in flight (committed)."""

    delivery: Delivery
    #: The fence was changed (``delivery.fence`` at ``delivery.fence_revision``): send it.
    fence_changed: bool
    #: The ``airspace_changed`` alarm, where the route now meets a zone of the write.
    alarm: DeliveryEvent | None


class CommandDispatcher(Protocol):
    async def dispatch(self, command: CommandRecord, delivery: Delivery) -> None:
        """Send ``command`` (already committed as PENDING) for ``delivery`` to its vehicle.

        ``delivery`` has its points, parcel and vehicle loaded. Problems reaching
        the vehicle are recorded on the command (failed / timed out), not raised.
        """
        ...

    async def fences_changed(self, changes: list[FenceChange]) -> None:
        """Show the changes' alarms live and send each changed fence to its vehicle: now, or
        when its agent connects again. Raises nothing for a vehicle out of reach."""
        ...
