"""How the parts of a kernel are compiled.

A kernel is composed of small compiled functions. Those that work on one
lane (a user's drift, a tangent by the Jacobian, a state check) are inlined
into their caller (``inline="always"``), so that the loop over the lanes
around them vectorises. The larger parts that run over a chunk's lanes once
per step (the recorders, the noise draws, the renormalisation, the redraws)
are compiled as functions of their own and called (:data:`kernel_part`):
inlined into the chunk loop, they multiplied its compile time for no speed.
They carry the kernel's floating-point flags (:data:`FASTMATH`), so that a
part gives the same bits whether inlined or called.
"""

from __future__ import annotations

from numba import njit

# fused multiply-add only: no reassociation, results stay reproducible run to run
FASTMATH = {"contract"}

#: the decorator of a kernel part that is called, not inlined
kernel_part = njit(fastmath=FASTMATH)
