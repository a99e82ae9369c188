"""The compiled kernels (issue 11); everything else about the package is in pyproject.toml.

``optional=True``: where no C compiler is available the install goes on without a kernel and
each kernel's Python or numpy reference path runs, with one warning (controllers/compiled.py).
``-ffp-contract=off``: no fused multiply-add, so a product followed by a sum rounds as in numpy
on every machine (gcc contracts by default where the target has FMA, e.g. aarch64).
"""

from setuptools import Extension, setup


def kernel(name: str, source: str, depends: tuple[str, ...] = ()) -> Extension:
    """One optional kernel, compiled as every other one."""
    return Extension(
        name,
        sources=[source],
        depends=list(depends),
        extra_compile_args=["-O3", "-ffp-contract=off"],
        optional=True,
    )


setup(
    ext_modules=[
        kernel("coordland._loop", "coordland/_loop.c"),
        kernel("coordland._coordination", "coordland/_coordination.c"),
        kernel("coordland.controllers.fuzzy._mamdani", "controllers/fuzzy/_mamdani.c"),
        kernel("coordland.controllers.allocation._wls", "controllers/allocation/_wls.c"),
        kernel("coordland.controllers.smc._smc", "controllers/smc/_smc.c"),
        kernel("coordland.controllers.rmnc._rough", "controllers/rmnc/_rough.c"),
        kernel("coordland.log._calls", "coordland/log/_calls.c"),
        kernel("coordland.log._logread", "coordland/log/_logread.c", ("coordland/log/_pow5.h",)),
    ]
)
