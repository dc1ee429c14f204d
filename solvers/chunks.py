"""The paths of a batch cut into chunks: how many lanes a chunk holds, how long the chunks of a batch are,
and the chunks run side by side on numba's threads."""

from __future__ import annotations

import math
import warnings
from concurrent.futures import ThreadPoolExecutor

import numba
from numba.core.errors import NumbaPerformanceWarning

LANES = 128  # paths per chunk of the fixed-step kernel, at most


def run_chunks(run_chunk, n: int, chunk: int, args: tuple) -> None:
    """Call ``run_chunk(a, e, *args)`` for the chunks ``[a, e)`` of ``n`` paths on ``numba.get_num_threads()``
    threads (``run_chunk`` is compiled with ``nogil=True``, so they run side by side).

    The first call compiles ``run_chunk`` here, in the calling thread, with numba's note that the parallel
    options found nothing to transform silenced (they are set for the code generation, see NO_PARFORS).

    Parameters
    ----------
    run_chunk : numba dispatcher
        The compiled chunk function, ``run_chunk(a, e, *args)`` for the paths ``a:e``.
    n : int
        Number of paths.
    chunk : int
        Paths per chunk (the last chunk may be shorter).
    args : tuple
        The remaining arguments, the same for every chunk.
    """
    starts = list(range(0, n, chunk))
    if not run_chunk.signatures and starts:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NumbaPerformanceWarning)
            run_chunk(starts[0], min(n, starts[0] + chunk), *args)
        starts = starts[1:]
    threads = min(numba.get_num_threads(), len(starts))
    if threads <= 1:
        for a in starts:
            run_chunk(a, min(n, a + chunk), *args)
        return
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for future in [pool.submit(run_chunk, a, min(n, a + chunk), *args) for a in starts]:
            future.result()


def chunk_size_for(n_paths: int, max_chunk: int = LANES) -> int:
    """Chunk length that splits ``n_paths`` evenly over the threads, at most ``max_chunk``.

    Parameters
    ----------
    n_paths : int
        Number of paths of the batch.
    max_chunk : int
        Upper limit (the kernel's lane count :data:`LANES`).

    Returns
    -------
    int
        ``ceil(n_paths / (threads * groups))`` with the fewest ``groups`` that keep it ``<= max_chunk``.
    """
    threads = numba.get_num_threads()
    groups = max(1, math.ceil(n_paths / (threads * max_chunk)))
    return max(1, math.ceil(n_paths / (threads * groups)))
