"""Calibration maths, orientation, chain, smoothing, peaks and retiming (DESIGN.md section 2).

The same maths as web/src/mocap, for batch work and the CLI; the two are held together by the
vectors in shared/vectors (tests/python/test_vectors.py, web/src/vectors.test.ts).
"""

from accmocap.mocap.inclination import inclination_deg

__all__ = ["inclination_deg"]
