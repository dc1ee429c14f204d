"""Running a problem's chunks here or on a Dask cluster (:func:`~stochgear.core.execution.map_chunks`), the section
points of a chunk,
and the progress bar."""

from __future__ import annotations

import numpy as np


def map_chunks(function, items: list, client=None, done=None) -> list:
    """``[function(item) for item in items]``, here or on a Dask cluster, in the order of ``items``.

    Parameters
    ----------
    function : callable
        A module-level function (it travels to the workers by reference).
    items : list
        Its arguments, one per call (problems, initial states, ...).
    client : distributed.Client or None
        ``None``: here, one after the other (the engine uses the local cores).
    done : callable or None
        Called with each item once its result is in (here: after each call; on a cluster: as each
        finishes), for a progress bar.

    Returns
    -------
    list
        The results, in order.
    """
    if client is not None:
        from distributed import as_completed

        futures = client.map(function, items, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        results = [None] * len(items)
        for future in as_completed(futures):
            i = index[future.key]
            results[i] = future.result()
            if done is not None:
                done(items[i])
        return results
    results = []
    for item in items:
        results.append(function(item))
        if done is not None:
            done(item)
    return results


def section_points(job: tuple) -> tuple[np.ndarray, np.ndarray]:
    """One chunk of a problem run to the last of its section samples (module level: it travels to Dask workers).

    Parameters
    ----------
    job : (Problem, float, int, ndarray (dim, m) or None)
        The chunk's problem (``m`` paths), the section's first sample and number of samples
        (:meth:`stochgear.core.problem.Problem.section`), and the initial states (``None``: the problem's own).

    Returns
    -------
    points : ndarray (m, count, d)
        The section states, a phase form's phase left out (:meth:`stochgear.core.problem.Problem.without_phase`; NaN
        for a
        flagged path).
    status : ndarray (m,)
        The engine's codes.
    """
    problem, start, count, x0 = job
    return _section(problem, start, count, x0, False)


def section_points_to_stop(job: tuple) -> tuple[np.ndarray, np.ndarray]:
    """:func:`section_points`, a diverged path's states kept up to its stop (NaN from there on).

    Parameters
    ----------
    job : (Problem, float, int, ndarray (dim, m) or None)
        As :func:`section_points` takes it.

    Returns
    -------
    points : ndarray (m, count, d)
    status : ndarray (m,)
    """
    problem, start, count, x0 = job
    return _section(problem, start, count, x0, True)


def _section(problem, start: int, count: int, x0, keep_before_stop: bool) -> tuple[np.ndarray, np.ndarray]:
    sol = problem.run(
        (start + count - 1) * problem.period,
        samples=[problem.section(start, count)],
        x0=x0,
        keep_before_stop=keep_before_stop,
    )
    return problem.without_phase(np.transpose(sol.samples[0], (2, 0, 1))), sol.status


class ProgressBar:
    """The engine's progress callback on a tqdm bar; until the first paths are done, the bar says why it waits.

    A compile notice from the engine (:meth:`compiling`), or, for a run on a cluster, that each worker
    loads or compiles its kernel before its first chunk, shows in the bar's description until the
    bar first moves.

    Parameters
    ----------
    total : int
        Paths (or chunks) of the run.
    desc : str
        The bar's label.
    unit : str
        What ``total`` counts.
    """

    #: what a bar on a cluster run says until the first chunk is in
    CLUSTER_NOTICE = "waiting for the workers (each loads or compiles its kernel before its first chunk)"

    def __init__(self, total: int, desc: str, unit: str = "path"):
        from tqdm.auto import tqdm

        self.bar, self.desc = tqdm(total=total, desc=desc, unit=unit), desc

    @classmethod
    def open(cls, enabled: bool, total: int, desc: str, *, client=None, unit: str = "path") -> ProgressBar | None:
        """A bar of ``total`` paths, or ``None`` when not ``enabled``.

        Parameters
        ----------
        enabled : bool
        total : int
        desc : str
        client : distributed.Client or None
            The run's cluster: the bar then says it waits for the workers until the first chunk is in.
        unit : str

        Returns
        -------
        ProgressBar or None
        """
        if not enabled:
            return None
        bar = cls(total, desc, unit)
        if client is not None:
            bar.waiting(cls.CLUSTER_NOTICE)
        return bar

    def __call__(self, done: int) -> None:
        self._restore()
        self.bar.n = done
        self.bar.refresh()

    def _restore(self) -> None:
        if self.bar.desc != self.desc:
            self.bar.set_description_str(self.desc, refresh=False)

    def waiting(self, message: str) -> None:
        """Say in the bar's description why it has not moved yet (until it first moves).

        Parameters
        ----------
        message : str
        """
        self.bar.set_description_str(f"{self.desc}: {message}")

    def compiling(self, message: str) -> None:
        """Show the engine's compile notice in the bar's description (the engine calls it before compiling).

        Parameters
        ----------
        message : str
        """
        self.waiting(message)

    def update(self, n: int) -> None:
        """Advance the bar by ``n`` paths.

        Parameters
        ----------
        n : int
        """
        self._restore()
        self.bar.update(n)

    def close(self) -> None:
        """Close the bar."""
        self.bar.close()
