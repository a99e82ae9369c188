"""The compiled kernels (issue 11); everything else about the package is in pyproject.toml.

``optional=True``: where no C compiler is available the install goes on without a kernel and
the numpy reference path flies, with a one-time warning (controllers/fuzzy/engine.py).
``-ffp-contract=off``: no fused multiply-add, so a product followed by a sum rounds as in numpy
on every machine (gcc contracts by default where the target has FMA, e.g. aarch64).
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "coordland._loop",
            sources=["coordland/_loop.c"],
            extra_compile_args=["-O3", "-ffp-contract=off"],
            optional=True,
        ),
        Extension(
            "coordland.controllers.fuzzy._mamdani",
            sources=["controllers/fuzzy/_mamdani.c"],
            extra_compile_args=["-O3", "-ffp-contract=off"],
            optional=True,
        ),
        Extension(
            "coordland.controllers.allocation._wls",
            sources=["controllers/allocation/_wls.c"],
            extra_compile_args=["-O3", "-ffp-contract=off"],
            optional=True,
        ),
        Extension(
            "coordland.controllers.smc._smc",
            sources=["controllers/smc/_smc.c"],
            extra_compile_args=["-O3", "-ffp-contract=off"],
            optional=True,
        ),
        Extension(
            "coordland.controllers.rmnc._rough",
            sources=["controllers/rmnc/_rough.c"],
            extra_compile_args=["-O3", "-ffp-contract=off"],
            optional=True,
        ),
        Extension(
            "coordland.log._logread",
            sources=["coordland/log/_logread.c"],
            depends=["coordland/log/_pow5.h"],
            extra_compile_args=["-O3", "-ffp-contract=off"],
            optional=True,
        ),
    ]
)
