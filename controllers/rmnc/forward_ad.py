"""``torch.func.jacfwd`` for the R-MNC, without torch's notice about its own internals.

The first forward-mode AD call in a process imports ``torch._decomp.decompositions_for_jvp``
(``torch/autograd/forward_ad.py``, torch 2.13), which registers its decompositions through
``torch.jit.script`` and so emits torch's "`torch.jit.script` is deprecated" DeprecationWarning.
coordland never calls ``torch.jit.script``; the warning is about torch's code, not ours, and no
change here can act on it. That one import is done here, once, with that one message (and only
it) ignored; every other warning, from torch or elsewhere, is left as it is. After it, the lazy
import in torch finds the module loaded and warns no more.
"""

from __future__ import annotations

import warnings

from torch.func import jacfwd

with warnings.catch_warnings():
    warnings.filterwarnings(
        "ignore", message="`torch.jit.script` is deprecated", category=DeprecationWarning
    )
    import torch._decomp.decompositions_for_jvp  # noqa: F401

__all__ = ["jacfwd"]
