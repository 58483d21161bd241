"""Which sync edge starts the cycle, from the signal alone (DESIGN.md section 1).

The sync is a 50 % square wave: once a channel may be inverted its shape cannot say which edge
is slot 0. Cut on the edges as they arrived, the reference is either at position 15 (the sync
came as it left the board) or at position 7 (it came inverted). The reference is the one level
that never moves, on any board: so of the two positions it is the one that

- moves least while the sensors move (the slow spread of its restored level over the window),
- and is the quieter from cycle to cycle (a sensor's own noise is on every sensor slot, never on
  the reference; the card's noise is on both alike).

Neither assumes a voltage. The two are measured per window (``measure``), pooled over windows
(``EdgeEvidence.merge``: the motion of the most telling window, the noise of all) and weighed by
``decide``. Too little of both and the answer is "uncertain": the caller then asks a board
profile, or refuses; it never guesses. Python twin of web/src/dsp/startEdge.ts (the vectors in
shared/vectors/demux.decode hold the two to the same answer).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from accmocap.decode.tuning import tuning
from accmocap.signal import SIGNAL

POSITION_A = SIGNAL.reference_slot  # the reference's position when the sync came as it left
POSITION_B = (SIGNAL.reference_slot + SIGNAL.slots_per_cycle // 2) % SIGNAL.slots_per_cycle
# The moving candidate's slow spread must be this many times the still one's. The common drift
# of the DC restoration (an integrator's random walk) is the same on both, so a still sensor and
# the reference give a ratio near 1; a sensor axis that turns by 10 degrees gives some 30.
MOTION_RATIO = tuning("start_edge", "motion_ratio")
# ... and at least this share of the largest slot's spread: whatever of the other slots leaks
# into a position (ringing, a residual of the coupling's inverse; a few per cent at 8 kHz) must
# not pass for motion of its own.
MOTION_SHARE = tuning("start_edge", "motion_share")
# ... and stand out of that position's own noise (a spread within SPREAD_FROM..SPREAD_TO of white
# noise is 3.3 sigma): below this, a difference of spreads is a difference of noise, and counts
# as that.
MOTION_OVER_NOISE = tuning("start_edge", "motion_over_noise")
# Motion against noise: the noise may veto motion only when it is this decided the other way.
# The noise ratio of two equally quiet constants scatters as about 1/sqrt(cycles) (in log); six
# of those, or NOISE_MIN_LOG, whichever is larger, count as evidence.
NOISE_SIGMAS = tuning("start_edge", "noise_sigmas")
# A level beside big steps (the reference far from the sensors' levels) picks up some of them as
# the slot boundaries slide past the sample grid and the anti-aliasing filter rings: measured on
# the simulator, noise ratios up to 1.15 the wrong way at 22 kHz and 1.5 at 8 kHz. So the noise
# counts only from this ratio up, and only where a slot has NOISE_MIN_SAMPLES_PER_SLOT samples.
NOISE_MIN_LOG = float(np.log(tuning("start_edge", "noise_min_ratio")))
NOISE_MIN_SAMPLES_PER_SLOT = tuning("start_edge", "noise_min_samples_per_slot")
# percentiles of the detrended level that make the spread
SPREAD_FROM, SPREAD_TO = tuning("start_edge", "spread_from"), tuning("start_edge", "spread_to")
MIN_RUN_CYCLES = int(
    tuning("start_edge", "min_run_cycles")
)  # shorter runs of contiguous cycles are left out of the spread
TINY = tuning(
    "start_edge", "tiny_fs"
)  # full scale; keeps the ratios finite on noiseless simulated recordings


@dataclass
class EdgeEvidence:
    """What the recording says about the reference's position (A: 15, B: 7), pooled."""

    spread_a_fs: float = 0.0  # slow spread of position A's level in the most telling window
    spread_b_fs: float = 0.0
    spread_max_fs: float = 0.0  # the largest spread of any position in that window
    noise_a_sq: float = 0.0  # sum of squared second differences of position A's level, FS^2
    noise_b_sq: float = 0.0
    noise_n: int = 0  # second differences summed
    cycles: int = 0  # cycles looked at, over all windows
    windows: int = 0

    @property
    def motion_log(self) -> float:
        """ln(spread B / spread A): > 0 when A (15) is the steadier, i.e. the reference."""
        return float(np.log((self.spread_b_fs + TINY) / (self.spread_a_fs + TINY)))

    @property
    def motion_share(self) -> float:
        return max(self.spread_a_fs, self.spread_b_fs) / (self.spread_max_fs + TINY)

    @property
    def noise_log(self) -> float:
        """ln(rms noise B / rms noise A): > 0 when A is the quieter."""
        return float(0.5 * np.log((self.noise_b_sq + TINY) / (self.noise_a_sq + TINY)))

    @property
    def noise_threshold(self) -> float:
        return max(NOISE_MIN_LOG, NOISE_SIGMAS / np.sqrt(max(self.noise_n, 1)))

    def noise_rms_fs(self, position_a: bool) -> float:
        """rms noise of one position's level (a second difference has 6 times its variance)."""
        sq = self.noise_a_sq if position_a else self.noise_b_sq
        return float(np.sqrt(sq / max(self.noise_n, 1) / 6.0))

    def motion_score(self) -> float:
        """|motion_log| in units of the decision threshold (0 when the moving position's spread
        is too small a share of the largest, or within its own noise)."""
        if self.motion_share < MOTION_SHARE:
            return 0.0
        moving_a = self.spread_a_fs > self.spread_b_fs
        moving = max(self.spread_a_fs, self.spread_b_fs)
        if self.noise_n and moving < MOTION_OVER_NOISE * self.noise_rms_fs(moving_a):
            return 0.0
        return abs(self.motion_log) / float(np.log(MOTION_RATIO))

    def noise_score(self) -> float:
        return abs(self.noise_log) / self.noise_threshold if self.noise_n else 0.0

    def merge(self, other: EdgeEvidence) -> EdgeEvidence:
        """Pooled: the motion of whichever window tells more, the noise of both."""
        best = self if self.motion_score() >= other.motion_score() else other
        return EdgeEvidence(
            best.spread_a_fs,
            best.spread_b_fs,
            best.spread_max_fs,
            self.noise_a_sq + other.noise_a_sq,
            self.noise_b_sq + other.noise_b_sq,
            self.noise_n + other.noise_n,
            self.cycles + other.cycles,
            self.windows + other.windows,
        )


def measure(
    levels: np.ndarray, centers: np.ndarray, contiguous: np.ndarray, samples_per_slot: float
) -> EdgeEvidence:
    """Evidence from one window: (c, 16) restored slot levels of cycles cut on the sync's
    falling edges as it arrived, their window centres (samples), which cycles follow the one
    before without a gap, and the slot length (samples)."""
    c = levels.shape[0]
    if c < 8:
        return EdgeEvidence()
    # The restoration's integrators leave a constant and, for two stages, a slope and a
    # curvature, which a gap (a dropped run, a pulled cable) resets: so a quadratic is taken out
    # of every run of contiguous cycles, and the spread is that of the residuals of all runs.
    starts = np.flatnonzero(~contiguous)
    bounds = np.append(starts if starts.size and starts[0] == 0 else np.r_[0, starts], c)
    resid = []
    for lo, hi in itertools.pairwise(bounds):
        if hi - lo < MIN_RUN_CYCLES:
            continue
        t = centers[lo:hi] - centers[lo, 0]
        u = t / max(float(t[-1, -1]), 1.0)
        r = np.empty((hi - lo, SIGNAL.slots_per_cycle))
        for k in range(SIGNAL.slots_per_cycle):
            A = np.column_stack([np.ones(hi - lo), u[:, k], u[:, k] * u[:, k]])
            coef, *_ = np.linalg.lstsq(A, levels[lo:hi, k], rcond=None)
            r[:, k] = levels[lo:hi, k] - A @ coef
        resid.append(r)
    if not resid:
        return EdgeEvidence()
    pooled = np.concatenate(resid)
    lo_p, hi_p = np.percentile(pooled, [SPREAD_FROM, SPREAD_TO], axis=0)
    spreads = hi_p - lo_p
    # second differences across three cycles in a row: the slot's noise (and fast motion)
    ok = np.zeros(c, dtype=bool)
    ok[1:-1] = contiguous[1:-1] & contiguous[2:]
    if samples_per_slot < NOISE_MIN_SAMPLES_PER_SLOT:
        ok[:] = False
    idx = np.flatnonzero(ok)
    d_a = levels[idx + 1, POSITION_A] - 2 * levels[idx, POSITION_A] + levels[idx - 1, POSITION_A]
    d_b = levels[idx + 1, POSITION_B] - 2 * levels[idx, POSITION_B] + levels[idx - 1, POSITION_B]
    return EdgeEvidence(
        spread_a_fs=float(spreads[POSITION_A]),
        spread_b_fs=float(spreads[POSITION_B]),
        spread_max_fs=float(spreads.max()),
        noise_a_sq=float(np.dot(d_a, d_a)),
        noise_b_sq=float(np.dot(d_b, d_b)),
        noise_n=int(idx.size),
        cycles=c,
        windows=1,
    )


@dataclass
class StartEdge:
    sync_sign: float | None  # +1: cycles start on falling edges as received; None: uncertain
    decided_by: str  # "motion", "noise", "board profile" or "uncertain"
    evidence: EdgeEvidence

    @property
    def confidence(self) -> float:
        """How far past its threshold the deciding evidence is (>= 1 when decided from the
        signal; 0 when nothing tells)."""
        return max(self.evidence.motion_score(), self.evidence.noise_score())

    def to_report(self) -> dict[str, Any]:
        e = self.evidence
        return {
            "decided_by": self.decided_by,
            "confidence": round(float(self.confidence), 3),
            "motion_ratio": round(float(np.exp(abs(e.motion_log))), 3),
            "motion_share": round(e.motion_share, 4),
            # None where the noise was not usable (slots too short, see NOISE_MIN_SAMPLES_PER_SLOT)
            "noise_ratio": round(float(np.exp(abs(e.noise_log))), 4) if e.noise_n else None,
            "noise_ratio_needed": round(float(np.exp(e.noise_threshold)), 4) if e.noise_n else None,
            "cycles": e.cycles,
            "windows": e.windows,
        }


def decide(e: EdgeEvidence) -> StartEdge:
    """Motion first (the invariant itself), then noise; a strong contrary voice vetoes."""
    m_sign = 1.0 if e.motion_log > 0 else -1.0
    n_sign = 1.0 if e.noise_log > 0 else -1.0
    motion = e.motion_score() >= 1.0
    noise = e.noise_score() >= 1.0
    if motion and not (noise and n_sign != m_sign):
        return StartEdge(m_sign, "motion", e)
    if noise and not (e.motion_score() >= 0.5 and m_sign != n_sign):
        return StartEdge(n_sign, "noise", e)
    return StartEdge(None, "uncertain", e)
