"""One small class per state of the delivery machine; ``PHASES`` maps each state to its phase."""

from __future__ import annotations

from skydrop_contracts.enums import AgentState

from .base import Phase
from .drop import LandedPhase, ReleasingPhase
from .emergency import (
    AbortedPhase,
    CompletedPhase,
    EmergencyLandingPhase,
    FailedPhase,
    HoldPhase,
    IdlePhase,
    ReadyPhase,
    ReturnHomePhase,
)
from .flight import EnroutePhase, ReturningPhase, ReturnTakeoffPhase, TakeoffPhase
from .landing import ApproachPhase, HomeLandingPhase, PositionLandingPhase, PrecisionLandingPhase

PHASES: dict[AgentState, type[Phase]] = {
    cls.state: cls
    for cls in (
        IdlePhase,
        ReadyPhase,
        TakeoffPhase,
        EnroutePhase,
        ApproachPhase,
        PrecisionLandingPhase,
        PositionLandingPhase,
        LandedPhase,
        ReleasingPhase,
        ReturnTakeoffPhase,
        ReturningPhase,
        HomeLandingPhase,
        CompletedPhase,
        HoldPhase,
        EmergencyLandingPhase,
        ReturnHomePhase,
        AbortedPhase,
        FailedPhase,
    )
}
assert set(PHASES) == set(AgentState), "every agent state needs a phase"

__all__ = ["PHASES", "Phase"]
