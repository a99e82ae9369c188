"""Imported by the batch forkserver alone (``coordland.batch`` preloads it there): from then on
the forkserver dies when the supervising process dies.

CPython's forkserver is meant to exit when its ``alive`` pipe reaches EOF, but it was seen to
outlive a supervisor killed with SIGKILL (reparented to init, still serving), so its batch
children, whose own parent-death signal is tied to the forkserver, lived on as orphans. With
``PR_SET_PDEATHSIG`` here the kernel kills the forkserver with its parent, and then its
children with it (``coordland.batch.die_with_parent``). Never import this in the supervisor:
it would tie the supervisor's life to its own parent (a shell, ``nohup``).
"""

import os

from coordland.batch import die_with_parent

die_with_parent(os.getppid())
