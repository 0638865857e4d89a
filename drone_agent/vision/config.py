"""Every gain, threshold, profile and policy of the vision landing, with documented defaults.

Defaults follow the paper where it gives a figure (the stepped descent
profile 0.1 / 0.5 / 0.3 m/s, 5 m and 0.3 m thresholds; keep the last
estimate while the marker is unseen) and the measured landing bench
elsewhere. The agent reads a ``LandingConfig`` from its settings (the
``[landing]`` section / ``SKYDROP_AGENT_LANDING__*``) and may override fields
per delivery.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

Gain = Annotated[float, Field(ge=0.0, le=20.0)]


class DescentProfile(StrEnum):
    PAPER = "paper"  # 0.1 m/s while > 5 m off, 0.5 m/s within 5 m, 0.3 m/s below 0.3 m
    GATED = "gated"  # hold height until within a height-scaled gate (PX4/ArduPilot style)


class NotFoundPolicy(StrEnum):
    POSITION_LAND = "position_land"  # the paper: land on dp_n by position
    SEARCH = "search"  # fly an expanding square around dp_n first


class EstimateFilter(StrEnum):
    NONE = "none"  # the paper: the latest per-frame estimate
    KALMAN = (
        "kalman"  # constant-position Kalman filter in NED with height-scaled noise and outlier gate
    )
    RELATIVE = "relative"  # the same on the marker's offset from the vehicle: immune to GPS drift


class EstimateFrame(StrEnum):
    NAVIGATION = "navigation"  # the autopilot's EKF position: moves with the GPS's wander
    ODOMETRY = "odometry"  # from the first sighting on, the EKF's velocity integrated: does not


class LandingConfig(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    # -- detection and geolocation
    min_score: float = Field(0.5, ge=0.0, le=1.0, description="detections below this are ignored")
    rangefinder_position_body_m: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.22),
        description="range finder beam origin in FRD (the sim's default: 0.22 m below the CoM)",
    )
    max_range_m: float = Field(
        40.0, gt=0.0, description="range readings above this are not trusted"
    )
    range_agreement_m: float = Field(
        3.0,
        gt=0.0,
        description="a range reading further than this (+10 % of the height) from the altitude "
        "above the target is off the pad's surface (beside a roof, on a parapet): the altitude "
        "is used instead",
    )
    max_jump_m: float = Field(
        3.0,
        gt=0.0,
        description="a per-frame fix this far from the estimate is an outlier once tracking",
    )

    # -- guidance v = R(psi) (Kp e + Kd de/dt), gains per body axis (forward, right)
    kp: tuple[Gain, Gain] = Field(
        (4.0, 4.0),
        description="proportional gains, 1/s (capped by loop_gain_limit on a slow loop); a "
        "stiffer loop holds the vehicle over the pad in the gusts of the blind last metre",
    )
    kd: tuple[Gain, Gain] = Field(
        (0.15, 0.15), description="derivative gains (on the relative velocity), dimensionless"
    )
    max_horizontal_speed_m_s: float = Field(2.5, gt=0.0)
    loop_gain_limit: float = Field(
        0.35,
        gt=0.0,
        description="largest Kp x control period (in the vehicle's time): a slower loop (a loaded "
        "machine, an autopilot faster than real time) gets lower gains and stays damped",
    )

    # -- descent profile
    profile: DescentProfile = DescentProfile.PAPER
    far_error_m: float = Field(
        5.0, gt=0.0, description="paper: above this horizontal error descend slowly"
    )
    far_descent_m_s: float = Field(0.1, ge=0.0, description="paper: descent speed while far off")
    descent_m_s: float = Field(0.5, gt=0.0, description="paper: descent speed within far_error_m")
    final_height_m: float = Field(
        0.3, ge=0.0, description="paper: the last stage starts at this relative height"
    )
    final_descent_m_s: float = Field(
        0.3, gt=0.0, description="paper: descent speed of the last stage"
    )
    final_gate_height_m: float = Field(
        1.0,
        ge=0.0,
        description="paper: from this height down to the pad, descend only while the "
        "horizontal error is within final_gate_m (gusts push the vehicle off in the last metre)",
    )
    final_gate_m: float = Field(
        0.2,
        ge=0.0,
        description="paper: the final approach's horizontal acceptance radius (PX4 precland's "
        "PLD_HACC_RAD); 0 is the paper's profile exactly",
    )
    gate_lookahead_s: float = Field(
        0.5,
        ge=0.0,
        description="the gates judge the horizontal error this far ahead too (at the current "
        "velocity): no descending while a gust carries the vehicle off the pad",
    )
    gate_timeout_s: float = Field(
        20.0,
        gt=0.0,
        description="held this long in all by a gate within final_gate_height_m of the pad: "
        "finish the descent regardless (wind that never lets the vehicle settle)",
    )
    gate_min_m: float = Field(
        0.15, gt=0.0, description="gated: horizontal error allowed at the ground"
    )
    gate_per_height: float = Field(
        0.12, ge=0.0, description="gated: extra allowed error per metre of height"
    )
    gated_descent_per_height: float = Field(
        0.2, ge=0.0, description="gated: descent speed per metre of height, 1/s"
    )
    gated_descent_max_m_s: float = Field(1.0, gt=0.0, description="gated: fastest descent")

    # -- unconfirmed sightings (the SSD's boxes its verifier rejects: Sighting.candidates)
    candidate_min_score: float = Field(
        0.3, ge=0.0, le=1.0, description="a candidate's least score to keep the marker tracked"
    )
    candidate_gate_m: float = Field(
        0.5, gt=0.0, description="how near the estimate (+5 % of the height) it must put the pad"
    )
    candidate_track_s: float = Field(
        15.0,
        ge=0.0,
        description="how long after the last detection candidates alone keep the marker tracked "
        "(0: never); they never move the estimate",
    )

    # -- estimate filter
    filter: EstimateFilter = EstimateFilter.RELATIVE
    frame: EstimateFrame = Field(
        EstimateFrame.ODOMETRY,
        description="the frame L is kept and reported in (landing_frame.py); a position landing "
        "always flies to L carried into the autopilot's frame",
    )
    filter_process_std_m_s: float = Field(
        0.05, ge=0.0, description="random walk of the marker estimate (GPS drift)"
    )
    filter_meas_std_m: float = Field(0.03, gt=0.0, description="per-frame fix noise at the marker")
    filter_meas_std_per_height: float = Field(
        0.012, ge=0.0, description="extra fix noise per metre of height"
    )

    # -- marker never found over dp_n
    acquire_timeout_s: float = Field(
        10.0, gt=0.0, description="time to first detection before the not-found policy"
    )
    not_found_policy: NotFoundPolicy = NotFoundPolicy.POSITION_LAND
    search_leg_m: float = Field(3.0, gt=0.0, description="search: spacing of the expanding square")
    search_speed_m_s: float = Field(1.0, gt=0.0)
    search_timeout_s: float = Field(
        60.0, gt=0.0, description="search: then land by position on dp_n"
    )

    # -- marker lost during the descent
    blind_height_m: float = Field(
        1.0,
        ge=0.0,
        description="below this lens height the pad overfills the view: fixes are not used, the "
        "descent goes on on the last estimate",
    )
    lost_hold_after_s: float = Field(
        0.5, gt=0.0, description="unseen this long: stop descending and hold on the last estimate"
    )
    lost_climb_after_s: float = Field(
        3.0, gt=0.0, description="unseen this long: climb to reacquire"
    )
    climb_m_s: float = Field(0.5, gt=0.0)
    max_climb_m: float = Field(
        5.0,
        ge=0.0,
        description="climb at most this far above the lowest point the marker was lost at, and "
        "never above where the landing began",
    )
    lost_give_up_s: float = Field(
        20.0, gt=0.0, description="unseen this long: position landing on the last estimate"
    )

    landing_timeout_s: float = Field(
        150.0,
        gt=0.0,
        description="no touchdown this long after the landing began (search included): position "
        "landing on the last estimate",
    )

    # -- touchdown and the loop
    touchdown_range_m: float = Field(
        0.12,
        ge=0.0,
        description="range reading at which the vehicle is on the pad, where the descent profile "
        "lets it down (off the pad the gate holds it and such a reading is noise)",
    )
    setpoint_rate_hz: float = Field(
        20.0, ge=2.0, le=100.0, description="rate the agent streams setpoints (PX4 needs > 2 Hz)"
    )
    estimate_event_interval_s: float = Field(
        2.0, gt=0.0, description="a LANDING_ESTIMATE event at most this often"
    )
    snapshot_interval_s: float = Field(
        2.0, ge=0.2, description="camera snapshots for the UI at most this often"
    )
