"""When the SSD's verified box is a detection: the threshold and what a second test adds.

The verifier's probability alone must reach ``threshold``. A box a second,
differently failing test confirms needs less: its odds (p / (1 - p)) are
multiplied by ``confirmed_odds``, as a likelihood ratio would. Two tests confirm:
the H's outline fitted in the box's crop (``classical.find_h``), and the network
itself scoring the proposal at least ``confirming_proposal`` (1.0: never). On real
photographs the verifier holds many true pads at 0.85-0.97 where the H's outline
agrees, and the renders' look-alikes it lets by at those scores rarely show one
(``drone_agent/vision/MODEL.md``, "The operating point").
``lab.operating_point`` chooses the three numbers from held-out renders.
"""

from __future__ import annotations

from dataclasses import dataclass

from drone_agent.vision.detectors.base import Detection

# operating_point --seeds 0,1,2,3 --negatives 3000: the most recall on the worst seed whose false
# detections on renders without a pad stay within 1 per 1000 frames on every seed and, pooled,
# with 95 % confidence. Only the H's outline confirms: with this verifier a network score as
# confirmation lets look-alikes by on the renders. Check a new point with the e2e delivery too:
# one chosen on seeds 0-3 with an earlier verifier (0.99, odds 5, the network confirming) found
# as much on the renders, but the simulator's delivery then lost the roof pad from 10 m down.
SCORE_THRESHOLD = 0.985
CONFIRMED_ODDS = 8.0  # a box with the H's outline passes from a verifier probability of 0.891
CONFIRMING_PROPOSAL = 1.0  # no network score confirms


@dataclass(frozen=True, slots=True)
class OperatingPoint:
    threshold: float = SCORE_THRESHOLD
    confirmed_odds: float = CONFIRMED_ODDS
    confirming_proposal: float = CONFIRMING_PROPOSAL

    def __post_init__(self) -> None:
        if not 0.0 <= self.threshold < 1.0:
            raise ValueError(f"operating threshold must be within [0, 1), got {self.threshold}")
        if self.confirmed_odds < 1.0:
            raise ValueError(f"confirmed odds must be at least 1, got {self.confirmed_odds}")
        if not 0.0 <= self.confirming_proposal <= 1.0:
            raise ValueError(
                f"confirming proposal score must be within [0, 1], got {self.confirming_proposal}"
            )

    def confirmed(self, d: Detection) -> bool:
        """Whether a second test agrees with the verifier on this box."""
        return d.outline_px is not None or (
            d.proposal_score is not None and d.proposal_score >= self.confirming_proposal
        )

    def score(self, d: Detection) -> float:
        """The box's score at this point: the verifier's probability, its odds multiplied
        where a second test confirms it."""
        return self.boosted(d.score) if self.confirmed(d) else d.score

    def boosted(self, p: float) -> float:
        """A confirmed box's score: the probability ``p`` with its odds multiplied."""
        k = self.confirmed_odds
        return k * p / (1.0 - p + k * p) if p > 0.0 else 0.0

    @property
    def least_probability(self) -> float:
        """The least verifier probability that can become a detection (a confirmed box's)."""
        t, k = self.threshold, self.confirmed_odds
        return t / (t + k * (1.0 - t))
