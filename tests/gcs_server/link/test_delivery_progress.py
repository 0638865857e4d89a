"""The agent-state → delivery/parcel status mapping, as whole event sequences."""

from __future__ import annotations

import pytest

from gcs_server.services.delivery_progress import progress_after
from skydrop_contracts.enums import AgentState as S
from skydrop_contracts.enums import DeliveryStatus as D
from skydrop_contracts.enums import EventKind as K
from skydrop_contracts.enums import ParcelStatus as P

Step = tuple[K, S]


def run(steps: list[Step]) -> tuple[D, P]:
    delivery, parcel = D.STARTING, P.ASSIGNED
    for kind, state in steps:
        progress = progress_after(delivery, parcel, kind, state)
        if progress is not None:
            delivery, parcel = progress.delivery, progress.parcel
    return delivery, parcel


def changes(state: S) -> Step:
    return (K.STATE_CHANGED, state)


OUTBOUND = [
    changes(S.READY),
    changes(S.TAKEOFF),
    changes(S.ENROUTE),
    (K.WAYPOINT_REACHED, S.ENROUTE),
]
AT_MARKER = [changes(S.APPROACH), changes(S.PRECISION_LANDING), changes(S.LANDED)]
HOMEWARD = [changes(S.RETURN_TAKEOFF), changes(S.RETURNING), changes(S.HOME_LANDING)]
RELEASE = [changes(S.RELEASING), (K.PARCEL_RELEASED, S.RELEASING)]


@pytest.mark.parametrize(
    ("steps", "expected"),
    [
        pytest.param([changes(S.READY)], (D.STARTING, P.ASSIGNED), id="ready-waits"),
        pytest.param(OUTBOUND, (D.IN_FLIGHT, P.IN_FLIGHT), id="outbound"),
        pytest.param(OUTBOUND + AT_MARKER + RELEASE, (D.RETURNING, P.DELIVERED), id="released"),
        pytest.param(
            OUTBOUND + AT_MARKER + RELEASE + HOMEWARD + [changes(S.COMPLETED)],
            (D.COMPLETED, P.DELIVERED),
            id="full-delivery",
        ),
        pytest.param(
            OUTBOUND
            + AT_MARKER
            + [(K.DROP_DECISION, S.LANDED)]
            + HOMEWARD
            + [changes(S.COMPLETED)],
            (D.RETURNED, P.RETURNED),
            id="no-go-returns-with-parcel",
        ),
        pytest.param(
            OUTBOUND + [changes(S.HOLD), changes(S.RETURN_HOME), changes(S.COMPLETED)],
            (D.RETURNED, P.RETURNED),
            id="recalled",
        ),
        pytest.param(
            OUTBOUND + [changes(S.EMERGENCY_LANDING), changes(S.ABORTED)],
            (D.ABORTED, P.FAILED),
            id="land-now-mid-route",
        ),
        pytest.param(
            OUTBOUND + AT_MARKER + RELEASE + HOMEWARD[:2] + [changes(S.ABORTED)],
            (D.ABORTED, P.DELIVERED),
            id="abort-after-drop-keeps-delivered",
        ),
        pytest.param(
            [(K.PREFLIGHT, S.IDLE), changes(S.FAILED)],
            (D.FAILED, P.REGISTERED),
            id="preflight-failed",
        ),
        pytest.param(OUTBOUND + [(K.ERROR, S.FAILED)], (D.FAILED, P.FAILED), id="fault-in-flight"),
    ],
)
def test_sequences(steps: list[Step], expected: tuple[D, P]) -> None:
    assert run(steps) == expected


def test_never_moves_backwards() -> None:
    # A replayed outbound event after the drop must not undo "returning".
    assert progress_after(D.RETURNING, P.DELIVERED, K.STATE_CHANGED, S.ENROUTE) is None
    assert progress_after(D.IN_FLIGHT, P.IN_FLIGHT, K.STATE_CHANGED, S.READY) is None


@pytest.mark.parametrize("terminal", [D.COMPLETED, D.RETURNED, D.ABORTED, D.FAILED, D.CANCELLED])
def test_terminal_is_final(terminal: D) -> None:
    for state in S:
        assert progress_after(terminal, P.DELIVERED, K.STATE_CHANGED, state) is None
