"""Only for the decoder's optional C kernel; everything else is in pyproject.toml.

The kernel is optional: without a C compiler the install still succeeds and the decoder uses
its numpy/scipy path (the same numbers, about twice as slow).
"""

import os

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "accmocap.decode._kernels",
            sources=["server/accmocap/decode/_kernels.c"],
            # no fused multiply-adds: the kernels are held to numpy's arithmetic, to the bit
            extra_compile_args=["-O3", "-ffp-contract=off"],
            libraries=["m"] if os.name == "posix" else [],  # ceil, floor
            optional=True,
        )
    ]
)
