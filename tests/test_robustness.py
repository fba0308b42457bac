"""No orphans, no silent overwrite: pool workers die with their parent; output locks."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from smile_sb3._lock import LOCK_NAME, OutputLockedError, lock_output
from smile_sb3.cli import main

_POOL_PARENT = """
import os, sys, time
from pathlib import Path
from smile_sb3.experiments.runner import run_tasks

def work(i):
    Path(sys.argv[1], f"worker{i}.{os.getpid()}").write_text("")
    time.sleep(120)
    return i

if __name__ == "__main__":
    run_tasks(work, [0, 1], jobs=2, progress=False, chunksize=1)
"""

_HOLDER = """
import sys, time
from smile_sb3._lock import lock_output
with lock_output(sys.argv[1], file=sys.argv[2] == "file"):
    print("locked", flush=True)
    time.sleep(120)
"""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/status") as f:
            state = next(ln for ln in f if ln.startswith("State:"))
        return "Z" not in state.split()[1]
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_pool_workers_exit_when_the_parent_is_killed(tmp_path: Path) -> None:
    script = tmp_path / "parent.py"
    script.write_text(textwrap.dedent(_POOL_PARENT))
    parent = subprocess.Popen([sys.executable, str(script), str(tmp_path)])
    try:
        deadline = time.monotonic() + 60
        while len(list(tmp_path.glob("worker*"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        pids = [int(p.name.split(".")[1]) for p in tmp_path.glob("worker*")]
        assert len(pids) == 2 and all(_alive(p) for p in pids)
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        deadline = time.monotonic() + 10
        while any(_alive(p) for p in pids) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(_alive(p) for p in pids), "pool workers outlived their parent"
    finally:
        parent.kill()
        for p in tmp_path.glob("worker*"):
            try:
                os.kill(int(p.name.split(".")[1]), signal.SIGKILL)
            except ProcessLookupError:
                pass


def _hold(target: Path, kind: str = "folder") -> subprocess.Popen[str]:
    holder = subprocess.Popen([sys.executable, "-c", _HOLDER, str(target), kind],
                              stdout=subprocess.PIPE, text=True)
    assert holder.stdout is not None and holder.stdout.readline().strip() == "locked"
    return holder


def test_second_run_into_a_locked_folder_fails_naming_folder_and_pid(tmp_path: Path,
                                                                     capsys) -> None:
    out = tmp_path / "run"
    holder = _hold(out)
    try:
        argvs = [
            ["develop", "--out", str(out), "--skills", "1"],
            ["reproduce", "four-room", "--out", str(out)],
            ["reproduce", "playworld", "--out", str(out)],
        ]
        for argv in argvs:
            assert main(argv) == 2
            err = capsys.readouterr().err.strip()
            assert len(err.splitlines()) == 1, err
            assert str(out) in err and f"pid {holder.pid}" in err and "in use" in err
        assert list(out.iterdir()) == [out / LOCK_NAME]  # nothing written by the second runs
    finally:
        holder.kill()
        holder.wait()
    # the holder died by SIGKILL: its stale lock (file with a dead pid) is taken over
    assert (out / LOCK_NAME).read_text().split() == [str(holder.pid)]
    with lock_output(out) as lock:
        assert lock.read_text().split() == [str(os.getpid())]
    assert not (out / LOCK_NAME).exists()


def test_train_save_locks_the_model_file(tmp_path: Path, capsys) -> None:
    model = tmp_path / "models" / "agent.zip"
    holder = _hold(model, "file")
    try:
        argv = ["train", "--env", "smile_sb3/FourRoom-v0", "--algo", "q", "--timesteps", "10",
                "--save", str(tmp_path / "models" / "agent")]
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert "model file" in err and str(model) in err and f"pid {holder.pid}" in err
        assert not model.exists()
    finally:
        holder.kill()
        holder.wait()


def test_lock_in_process_and_empty_folders_removed(tmp_path: Path) -> None:
    out = tmp_path / "a" / "b"
    with lock_output(out):
        msg = rf"output folder {out} is in use .*pid {os.getpid()}"
        with pytest.raises(OutputLockedError, match=msg), lock_output(out):
            pass
    assert not (tmp_path / "a").exists()  # made for the lock, nothing written: removed
    with lock_output(out):
        (out / "results.json").write_text("{}")
    assert sorted(p.name for p in out.iterdir()) == ["results.json"]
