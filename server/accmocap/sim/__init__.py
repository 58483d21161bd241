"""The board and sound-card simulator (DESIGN.md section 4): motion truth in, stereo WAV out.

- ``simulate(motion, profile="ideal", duration_s=10.0, seed=0, overrides=None) -> Simulation``
- ``simulate_to_wav(out_wav, truth_csv=None, motion="static", profile="ideal", duration_s=10.0,
  seed=0, overrides=None, progress=None) -> dict`` (the sidecar metadata)
- ``PROFILES``: named sound-card profiles; ``parameter_table()``: every ``--set`` key with its
  default and unit; ``accmocap.sim.metrics``: the accuracy yardsticks every benchmark uses.
"""

from accmocap.sim.params import PROFILES, describe_parameters, parameter_table

_SIMULATION = {"TRUTH_COLUMNS", "Simulation", "sidecar_path", "simulate", "simulate_to_wav"}


def __getattr__(name: str):
    # the simulation pulls in scipy.signal; `accmocap --help` only needs the parameters
    if name in _SIMULATION:
        from accmocap.sim import simulation

        return getattr(simulation, name)
    raise AttributeError(f"module 'accmocap.sim' has no attribute {name!r}")


__all__ = [
    "PROFILES",
    "TRUTH_COLUMNS",
    "Simulation",
    "describe_parameters",
    "parameter_table",
    "sidecar_path",
    "simulate",
    "simulate_to_wav",
]
