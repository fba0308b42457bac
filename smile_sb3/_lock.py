"""An exclusive lock on a run's output (a folder, or one output file), held for the run.

Two runs writing into the same ``--out`` would overwrite each other's files silently; the
second one gets :class:`OutputLockedError` instead, naming the output and the holder's pid.

The lock is a file holding the pid of its holder. On POSIX it is also ``flock``-ed, so the
kernel releases it when the holder dies, however it dies (``SIGKILL`` included); elsewhere it is
created with ``O_EXCL`` and a lock file whose pid is no longer alive is taken over.
"""

from __future__ import annotations

import contextlib
import errno
import os
from collections.abc import Iterator
from pathlib import Path

__all__ = ["LOCK_NAME", "OutputLockedError", "lock_output"]

LOCK_NAME = ".smile-sb3.lock"
"""Name of the lock file inside a locked output folder."""

try:
    import fcntl
except ImportError:  # pragma: no cover  (Windows)
    fcntl = None  # type: ignore[assignment]


class OutputLockedError(RuntimeError):
    """Another live process holds the lock on this output.

    Example:
        >>> issubclass(OutputLockedError, RuntimeError)
        True
    """


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, owned by someone else
        return True
    except OSError:
        return False
    return True


def _read_pid(path: Path) -> int:
    try:
        return int(path.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return -1


def _busy(target: Path, pid: int, what: str) -> OutputLockedError:
    holder = f"pid {pid}" if pid > 0 else "another process"
    return OutputLockedError(
        f"{what} {target} is in use by another run ({holder}); wait for it to finish or "
        "choose another one"
    )


def _acquire_flock(lock: Path, target: Path, what: str) -> int:
    assert fcntl is not None
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            os.close(fd)
            if exc.errno in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                raise _busy(target, _read_pid(lock), what) from None
            raise
        try:  # the holder before us may have removed the file after we opened it: retry
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    os.ftruncate(fd, 0)  # a stale pid of a dead holder is replaced
    os.write(fd, f"{os.getpid()}\n".encode())
    os.fsync(fd)
    return fd


def _acquire_excl(lock: Path, target: Path, what: str) -> int:  # pragma: no cover (no fcntl)
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            pid = _read_pid(lock)
            if _pid_alive(pid):
                raise _busy(target, pid, what) from None
            with contextlib.suppress(FileNotFoundError):
                lock.unlink()  # stale: its holder is dead
            continue
        os.write(fd, f"{os.getpid()}\n".encode())
        return fd
    raise _busy(target, _read_pid(lock), what)


@contextlib.contextmanager
def lock_output(
    target: str | os.PathLike[str], *, file: bool = False, what: str | None = None
) -> Iterator[Path]:
    """Hold an exclusive lock on an output folder (or, with ``file=True``, one output file).

    Missing folders are created (and removed again on release if they are still empty); a
    folder's lock file is ``target/.smile-sb3.lock``, an output file's is ``target.lock``.
    The lock file is removed on release; one left by a dead process is taken over.

    Args:
        target: the output folder or file.
        file: ``target`` is a file, not a folder.
        what: how the error message names ``target`` (default "output folder" / "output file").

    Yields:
        the lock file's path.

    Raises:
        OutputLockedError: a live process holds the lock (the message names ``target`` and its
            pid).

    Example:
        >>> import tempfile
        >>> d = tempfile.mkdtemp()
        >>> with lock_output(d) as lock:  # doctest: +ELLIPSIS
        ...     with lock_output(d):
        ...         pass
        Traceback (most recent call last):
        ...
        smile_sb3._lock.OutputLockedError: output folder ... is in use by another run (pid ...)...
    """
    path = Path(target)
    what = what or ("output file" if file else "output folder")
    folder = path.parent if file else path
    created = [p for p in (folder, *folder.parents) if not p.exists()]  # deepest first
    folder.mkdir(parents=True, exist_ok=True)
    lock = path.with_name(path.name + ".lock") if file else path / LOCK_NAME
    fd = (_acquire_flock if fcntl is not None else _acquire_excl)(lock, path, what)
    try:
        yield lock
    finally:
        with contextlib.suppress(FileNotFoundError):
            lock.unlink()
        os.close(fd)  # releases the flock
        for p in created:  # the folders made for the lock, if the run wrote nothing there
            try:
                p.rmdir()
            except OSError:
                break
