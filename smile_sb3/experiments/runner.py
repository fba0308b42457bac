"""Running an experiment's tasks: seeds (:func:`task_seed`), the process pool
(:func:`run_tasks`), the Ray backend (:class:`Backend`); results in task order, whatever runs
them, and no orphaned workers.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from smile_sb3.experiments.settings import check_jobs

__all__ = ["BACKENDS", "Backend", "run_tasks", "start", "task_seed"]

T = TypeVar("T")
R = TypeVar("R")

BACKENDS = ("local", "ray")
"""Where :class:`Backend` runs tasks: a local process pool or a Ray cluster."""


def task_seed(*keys: int) -> int:
    """A seed in ``[0, 2**32)`` determined by ``keys`` alone.

    Args:
        *keys: non-negative integers naming the task, e.g. ``(base_seed, dev_seed, goal, method)``.

    Returns:
        ``SeedSequence(keys).generate_state(1)[0]`` as a Python int.

    Raises:
        ValueError: no key, or a negative key.

    Example:
        >>> task_seed(0, 1, 2) == task_seed(0, 1, 2) != task_seed(0, 2, 1)
        True
    """
    if not keys:
        raise ValueError("task_seed needs at least one key")
    ks = [int(k) for k in keys]
    if min(ks) < 0:
        raise ValueError(f"task_seed keys must be >= 0, got {ks}")
    return int(np.random.SeedSequence(ks).generate_state(1)[0])


def _exit_with_parent(parent: int, poll_s: float = 0.5) -> None:
    """Make this (worker) process exit when process ``parent`` dies, even by ``SIGKILL``.

    Linux: ``prctl(PR_SET_PDEATHSIG, SIGTERM)`` (the kernel signals us when our parent dies);
    everywhere, also a daemon thread that checks every ``poll_s`` seconds that ``parent`` is
    alive (this covers other systems, a worker whose direct parent is not ``parent``, e.g. a
    forkserver, and a parent that died before the ``prctl``).
    """
    import signal
    import sys
    import threading
    import time

    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass

    direct = os.getppid()

    def alive() -> bool:
        if direct == parent and os.getppid() != direct:
            return False  # re-parented: our parent died (maybe not yet reaped, a zombie)
        try:
            os.kill(parent, 0)
        except ProcessLookupError:
            return False
        except OSError:
            return True  # e.g. PermissionError: it exists
        return True

    if not alive():
        os._exit(1)

    def watch() -> None:
        while alive():
            time.sleep(poll_s)
        os._exit(1)  # an orphaned worker: nobody will ever read its results

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _worker_init(
    parent: int, initializer: Callable[..., None] | None, initargs: tuple[Any, ...]
) -> None:
    _exit_with_parent(parent)
    if initializer is not None:
        initializer(*initargs)


def run_tasks(
    fn: Callable[[T], R],
    tasks: Sequence[T],
    jobs: int = 1,
    *,
    initializer: Callable[..., None] | None = None,
    initargs: tuple[Any, ...] = (),
    desc: str | None = None,
    progress: bool = True,
    chunksize: int | None = None,
) -> list[R]:
    """``[fn(t) for t in tasks]``, in a process pool when ``jobs > 1``.

    The result list is in task order whatever ``jobs`` is; as long as ``fn`` seeds itself from
    the task (see :func:`task_seed`), results are identical for every ``jobs``. Workers exit
    when this process dies, even by ``SIGKILL`` (no orphans).

    Args:
        fn: a picklable (module-level) function of one task.
        tasks: the tasks (picklable).
        jobs: worker processes; ``1`` runs in this process (``initializer`` is called here).
        initializer: called once per worker with ``initargs`` (e.g. to install shared, read-only
            data in module globals, so that it is not pickled with every task).
        initargs: arguments of ``initializer``.
        desc: progress bar label.
        progress: show a tqdm progress bar (on stderr).
        chunksize: tasks sent to a worker at once (default: about ``len(tasks) / (8 jobs)``).

    Returns:
        the results, in the order of ``tasks``.
    """
    from tqdm.auto import tqdm

    jobs = check_jobs(jobs)
    n = len(tasks)
    bar = tqdm(total=n, desc=desc, disable=not progress, smoothing=0.05, dynamic_ncols=True)
    out: list[R] = []
    try:
        if jobs == 1 or n <= 1:
            if initializer is not None:
                initializer(*initargs)
            for t in tasks:
                out.append(fn(t))
                bar.update(1)
            return out
        cs = chunksize or max(1, min(64, n // (8 * jobs)))
        with ProcessPoolExecutor(
            max_workers=min(jobs, n),
            initializer=_worker_init,
            initargs=(os.getpid(), initializer, initargs),
        ) as ex:
            for r in ex.map(fn, tasks, chunksize=cs):
                out.append(r)
                bar.update(1)
        return out
    finally:
        bar.close()


# --- the Ray backend -----------------------------------------------------------------------------
_RAY_STATE: dict[str, Any] = {}


def _ray_chunk(
    fn: Callable[[Any], Any],
    initializer: Callable[..., None] | None,
    initargs: tuple[Any, ...],
    token: str,
    chunk: list[Any],
) -> list[Any]:
    """Run ``chunk`` in a Ray worker (``initializer`` once per worker and call)."""
    if initializer is not None and _RAY_STATE.get("token") != token:
        initializer(*initargs)
        _RAY_STATE["token"] = token
    return [fn(t) for t in chunk]


def _import_ray() -> Any:
    try:
        import ray
    except ImportError as exc:
        raise RuntimeError(
            "backend='ray' needs Ray, which is not installed: pip install 'smile-sb3[ray]' "
            "(or use backend='local')"
        ) from exc
    return ray


class Backend:
    """Runs task lists locally (:func:`run_tasks`) or on Ray; results in task order either way.

    Args:
        jobs: worker processes of the local backend.
        progress: show progress bars (local backend).
        backend: ``"local"`` or ``"ray"``.
        address: the Ray cluster (empty: a local Ray instance, started and shut down here).

    Example:
        >>> Backend(jobs=1, progress=False).map(abs, [-2, 3])
        [2, 3]
    """

    def __init__(
        self, jobs: int = 1, progress: bool = True, backend: str = "local", address: str = ""
    ) -> None:
        self.jobs = jobs
        self.progress = progress
        self.ray: Any = None
        self.started = False
        self.calls = 0
        if backend == "ray":
            self.ray = _import_ray()
            if not self.ray.is_initialized():
                self.ray.init(address=address or None, include_dashboard=False)
                self.started = True

    def map(
        self,
        fn: Callable[[Any], Any],
        tasks: list[Any],
        *,
        initializer: Callable[..., None] | None = None,
        initargs: tuple[Any, ...] = (),
        desc: str = "",
        chunksize: int | None = None,
    ) -> list[Any]:
        """``[fn(t) for t in tasks]`` on the backend (``initializer`` once per worker)."""
        if self.ray is None:
            return run_tasks(
                fn,
                tasks,
                self.jobs,
                initializer=initializer,
                initargs=initargs,
                desc=desc,
                progress=self.progress,
                chunksize=chunksize,
            )
        ray = self.ray
        self.calls += 1
        token = f"{os.getpid()}-{id(self)}-{self.calls}"
        n_cpu = max(1, int(ray.cluster_resources().get("CPU", 1)))
        cs = chunksize or max(1, min(64, len(tasks) // (8 * n_cpu)))
        ref = ray.put(initargs)
        remote = ray.remote(_ray_chunk)
        futures = [
            remote.remote(fn, initializer, ref, token, tasks[i : i + cs])
            for i in range(0, len(tasks), cs)
        ]
        return [r for chunk in ray.get(futures) for r in chunk]

    def close(self) -> None:
        """Shut down the Ray instance this backend started (if any)."""
        if self.started:
            self.ray.shutdown()


def start(cfg: Any) -> tuple[float, Path, Backend]:
    """An experiment's start: ``cfg.validate()``, the clock (``time.perf_counter()``), the folder
    ``cfg.out`` made, and a local :class:`Backend` of ``cfg.jobs`` workers (``cfg.progress``)."""
    cfg.validate()
    t0 = time.perf_counter()
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    return t0, out, Backend(check_jobs(cfg.jobs), cfg.progress)
