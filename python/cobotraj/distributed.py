"""Planning a large collection of paths on a Dask cluster (``pip install 'cobotraj[dask]'``).

The paths are cut into chunks; each chunk is one Dask task in which a worker runs
:func:`cobotraj.plan_batch` (Rust, GIL released); the trajectories come back pickled (the robot,
knots, control points, planned points, limits and the repair rounds: about 80 bytes per planned
point, no sampled arrays, no certificate). Unpickling on the client checks the parts but does not certify: each
trajectory certifies itself again on its first ``report()`` (the certificate is never read from
a pickle), so unpickling costs about 3 % of planning (0.076 ms against 2.6 ms for the reference
path's trajectory: ``benches/results/distributed.md``). Units: mm, rad, s.

This module does not import Dask itself: it only calls the ``client``'s ``submit``, ``gather``
and ``nthreads``, so it imports without Dask installed and works with any
``distributed.Client``. Every worker needs cobotraj installed (the same version as the client).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from typing import Any, Literal

import numpy as np

from .batch import plan_batch, raise_first, read_paths
from .errors import invalid
from .robot import Robot

__all__ = ["plan_many"]

# With no chunk given: this many chunks per worker thread, so that a slow chunk does not leave
# the other threads idle at the end ...
_CHUNKS_PER_THREAD = 4
# ... but never so large a chunk that its result (about 50 kB per reference-size trajectory)
# crowds a worker's memory.
_MAX_AUTO_CHUNK = 1000


def _plan_chunk(paths: list[np.ndarray], robot: Robot, plan_kwargs: dict[str, Any]) -> list[Any]:
    """One task on a worker: the chunk planned by plan_batch, failures kept in their slots."""
    return plan_batch(paths, robot, errors="return", **plan_kwargs)


def plan_many(
    paths: Iterable[Any],
    robot: Robot,
    client: Any,
    v_max: float,
    a_max: float,
    chunk: int | None = None,
    errors: Literal["raise", "return"] = "raise",
    **plan_kwargs: Any,
) -> list[Any]:
    """Plan every path of ``paths`` on a Dask cluster, with the same limits for every path.

    Parameters
    ----------
    paths : iterable of array_like, each shape (N_k, 3)
        The tool paths, mm. They are converted to float64 here, so a path that is not an
        (N, 3) array of numbers fails at once, in its slot.
    robot : Robot
        The arm (it pickles as its construction arguments, about 100 bytes).
    client : distributed.Client
        The cluster to plan on. For a real cluster, ``Client("tcp://scheduler:8786")`` (the
        address that ``dask scheduler`` prints; start workers with
        ``dask worker tcp://scheduler:8786 --nthreads <cores>``); for one machine,
        ``Client(LocalCluster(n_workers=<cores>, threads_per_worker=1))``.
    v_max, a_max : float
        Tool speed (mm/s) and acceleration-norm (mm/s²) limits.
    chunk : int, optional
        Paths per task. A task costs the scheduler about 1 ms, so a chunk should take at least
        ~0.1 s to plan: for reference-size paths (686 points, a few ms each) 50 or more. Its
        result stays in the worker's memory until gathered (about 80 bytes per planned point).
        Default: enough chunks for four per worker thread (for load balance), at most 1000
        paths each.
    errors : {"raise", "return"}
        As for :func:`cobotraj.plan_batch`: ``"raise"`` raises the error of the first path that
        failed (lowest index) once every chunk ran; ``"return"`` leaves a failed path's
        exception in its slot. Either way ``path_index`` is the index in ``paths``.
    **plan_kwargs
        Any other argument of :func:`cobotraj.plan_batch`: ``j_max`` (mm/s³), ``joint_j_max``
        (rad/s³), ``l_step`` (mm), ``max_repair_rounds``, ``allow_singular``, ``threads``
        (planning threads inside one task; default 1, since Dask already runs one task per
        worker thread).

    Returns
    -------
    list of Trajectory (or PlanningError with ``errors="return"``), in the order of ``paths``.

    Raises
    ------
    InvalidInput
        A wrong type of argument (checked before anything is submitted; a bad limit value
        fails every path, in its slot, as in :func:`cobotraj.plan_batch`).
    PlanningError
        With ``errors="raise"``, the first failed path's error.
    """
    if errors not in ("raise", "return"):
        raise invalid(f'errors must be "raise" or "return", got {errors!r}')
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, numbers.Integral) or chunk < 1):
        raise invalid(f"chunk must be an integer >= 1 or None, got {chunk!r}")
    kwargs = {"v_max": v_max, "a_max": a_max, "threads": 1, **plan_kwargs}
    # An empty batch checks the robot and the arguments' types now, not once per task (their
    # values are checked per path, as in plan_batch).
    plan_batch([], robot, **kwargs)
    out, positions, slots, quats = read_paths(paths)
    # Pose paths travel as (N, 7): positions and quaternions.
    good = [p if q is None else np.column_stack([p, q]) for p, q in zip(positions, quats)]

    if good:
        if chunk is None:
            workers = max(1, sum(client.nthreads().values()))
            chunk = min(_MAX_AUTO_CHUNK, math.ceil(len(good) / (_CHUNKS_PER_THREAD * workers)))
        starts = range(0, len(good), chunk)
        # pure=False: the paths are not hashed for a task key (they are all different anyway).
        futures = [client.submit(_plan_chunk, good[s : s + chunk], robot, kwargs, pure=False) for s in starts]
        for s, results in zip(starts, client.gather(futures)):
            for k, r in zip(slots[s : s + chunk], results):
                if isinstance(r, BaseException):
                    r.path_index = k  # type: ignore[attr-defined]
                out[k] = r

    if errors == "raise":
        raise_first(out)
    return out
