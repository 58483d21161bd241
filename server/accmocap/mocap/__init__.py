"""Calibration maths, orientation, chain, smoothing, peaks and retiming (DESIGN.md section 2).

The same maths as web/src/mocap, for batch work and the CLI; the two are held together by the
vectors in shared/vectors (tests/python/test_vectors.py, web/src/vectors.test.ts).
"""

from accmocap.mocap.chain import chain_positions
from accmocap.mocap.inclination import inclination_deg
from accmocap.mocap.mounting import MountingCalibration, limb_from_sensor, mounting_calibration
from accmocap.mocap.orientation import global_from_limb, limb_reading
from accmocap.mocap.reliability import accel_error_g, frame_reliability, reliability
from accmocap.mocap.smoothing import lowpass_causal, lowpass_zero_phase
from accmocap.mocap.solve import SolveBone, solve_frames
from accmocap.mocap.twist import twist_at

__all__ = [
    "MountingCalibration",
    "SolveBone",
    "accel_error_g",
    "chain_positions",
    "frame_reliability",
    "global_from_limb",
    "inclination_deg",
    "limb_from_sensor",
    "limb_reading",
    "lowpass_causal",
    "lowpass_zero_phase",
    "mounting_calibration",
    "reliability",
    "solve_frames",
    "twist_at",
]
