"""GCS-core tests run with a recording dispatcher: the agent link is not their subject.

``dispatcher.sent`` lists every (command, delivery) the core handed over, in order;
nothing is sent anywhere, so commands stay pending as they do without a link.
"""

from __future__ import annotations

from collections.abc import AsyncIterator

import pytest

from gcs_server.config import Settings
from tests.support.gcs import Gcs, RecordingDispatcher, start_gcs


@pytest.fixture
def dispatcher() -> RecordingDispatcher:
    return RecordingDispatcher()


@pytest.fixture
async def gcs(gcs_settings: Settings, dispatcher: RecordingDispatcher) -> AsyncIterator[Gcs]:
    async with start_gcs(gcs_settings) as started:
        started.runtime.dispatcher = dispatcher
        yield started
