"""Option / OptionSet: structure, the versioned file, validation against the env."""

from __future__ import annotations

import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from smile_sb3 import Option, OptionSet, OptionsFileError


def _set() -> OptionSet:
    env = gym.make("smile_sb3/FourRoom-v0")
    s = OptionSet.for_env(env)
    rng = np.random.default_rng(0)
    s.add(Option(rng.integers(0, 4, 104), subgoal=40, initiation=rng.random(104) < 0.5,
                 n_actions=4, meta={"note": "first"}))
    s.add(Option(rng.integers(0, 5, 104), subgoal=90, n_actions=5))
    return s


def test_structure() -> None:
    s = _set()
    assert len(s) == 2 and s.n_actions == 6 and s.subgoals == [40, 90]
    assert not s[0].can_start(40) and s[0].terminates(40) and not s[0].terminates(41)
    assert s.prefix(1).subgoals == [40]
    with pytest.raises(ValueError, match="existed before it"):
        s.add(Option(np.zeros(104, dtype=np.int64), subgoal=3, n_actions=4))
    with pytest.raises(ValueError, match="policy actions must lie"):
        Option(np.array([0, 5]), subgoal=0, n_actions=4)
    with pytest.raises(TypeError, match="subgoal"):
        Option(np.array([0, 1]), subgoal=1.5)  # type: ignore[arg-type]


def test_round_trip_exact(tmp_path: Path) -> None:
    s = _set()
    path = s.save(tmp_path / "options")
    assert path.name == "options.zip"
    back = OptionSet.load(tmp_path / "options", gym.make("smile_sb3/FourRoom-v0"))
    assert back == s
    for a, b in zip(s, back):
        assert np.array_equal(a.policy, b.policy) and np.array_equal(a.initiation, b.initiation)
        assert a.name == b.name and a.meta == b.meta
    assert back.to_bytes() == s.to_bytes()  # deterministic bytes


def test_wrong_env_is_a_clear_error(tmp_path: Path) -> None:
    _set().save(tmp_path / "o")
    with pytest.raises(OptionsFileError, match="number of states differs|observation space"):
        OptionSet.load(tmp_path / "o", gym.make("FrozenLake-v1"))
    with pytest.raises(OptionsFileError, match="primitive actions"):
        OptionSet.load(tmp_path / "o", gym.make("Taxi-v4"))


@pytest.mark.parametrize("damage", ["truncate", "flip", "garbage"])
def test_corrupt_file_is_a_clear_error_and_untouched(tmp_path: Path, damage: str) -> None:
    path = _set().save(tmp_path / "o")
    data = bytearray(path.read_bytes())
    if damage == "truncate":
        data = data[: len(data) // 2]
    elif damage == "flip":
        with zipfile.ZipFile(path) as zf:
            info = zf.getinfo("option_000/policy.npy")
        data[info.header_offset + 60] ^= 0xFF
    else:
        data = bytearray(b"not a zip at all")
    path.write_bytes(bytes(data))
    with pytest.raises(OptionsFileError, match="corrupt|truncated|not a smile-sb3"):
        OptionSet.load(path, gym.make("smile_sb3/FourRoom-v0"))
    assert path.read_bytes() == bytes(data)


def test_other_version_and_missing(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        OptionSet.load(tmp_path / "nope", None)
    buf = tmp_path / "v.zip"
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("manifest.json", '{"format": "smile-sb3-options", "version": 99}')
    with pytest.raises(OptionsFileError, match="version 99"):
        OptionSet.load(buf, None)


def test_atomic_save_keeps_old_file_on_failure(tmp_path: Path, monkeypatch) -> None:
    s = _set()
    path = s.save(tmp_path / "o")
    before = path.read_bytes()
    import smile_sb3.options as mod

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(mod.os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        s.prefix(1).save(path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["o.zip"]  # no temp file left


def test_saved_file_has_the_usual_mode(tmp_path: Path) -> None:
    import os

    umask = os.umask(0o022)
    try:
        path = _set().save(tmp_path / "o")
    finally:
        os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o644


# --- files written by an earlier version ------------------------------------------------------
DATA = Path(__file__).parent / "data"


def _expected() -> dict:
    import json

    return json.loads((DATA / "expected.json").read_text(encoding="utf-8"))


def _manifest(data: bytes) -> dict:
    import io
    import json

    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        return json.loads(zf.read("manifest.json"))


def test_tabular_file_written_by_main_loads_and_rewrites_byte_for_byte() -> None:
    """tests/data/fourroom_tabular.zip was written by main 58ed1d1 (make_main_options.py)."""
    data = (DATA / "fourroom_tabular.zip").read_bytes()
    want = _expected()["fourroom_tabular"]
    opts = OptionSet.load(DATA / "fourroom_tabular.zip", gym.make("smile_sb3/FourRoom-v0"))
    assert opts.subgoals == want["subgoals"] == [23, 44]
    assert [o.policy.tolist() for o in opts] == want["policies"]
    assert [int(o.initiation.sum()) for o in opts] == want["initiation_sizes"]
    assert [o.n_actions for o in opts] == [4, 5] and type(opts[0]) is Option
    assert opts.to_bytes() == data  # the format is unchanged: same set, same bytes


def test_network_file_written_by_main_loads_and_acts_the_same() -> None:
    from smile_sb3.skills import NetworkOption

    env = gym.make("FrozenLake-v1", is_slippery=False)
    data = (DATA / "frozenlake_network.zip").read_bytes()
    want = _expected()["frozenlake_network"]
    opts = OptionSet.load(DATA / "frozenlake_network.zip", env)
    assert opts.subgoals == want["subgoals"]
    (opt,) = list(opts)
    assert isinstance(opt, NetworkOption)
    assert opt.policy.tolist() == want["policies"][0]
    np.testing.assert_allclose(opt.q_values(np.int64(0)), want["q_values_state_0"][0], atol=1e-5)
    assert [opt.act(s, np.int64(s)) for s in range(16)] == want["policies"][0]
    old, new = _manifest(data), _manifest(opts.to_bytes())
    for m in (old, new):
        for entry in m["options"]:
            entry["network"].pop("torch_version")
            entry["files"].pop("q_net.pt")  # torch.save's bytes may differ between versions
    assert new == old


def _with_kind(data: bytes, kind: str) -> bytes:
    import io
    import json

    buf = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(data)) as src, zipfile.ZipFile(buf, "w") as dst:
        for name in src.namelist():
            blob = src.read(name)
            if name == "manifest.json":
                manifest = json.loads(blob)
                manifest["options"][0]["kind"] = kind
                blob = json.dumps(manifest).encode()
            dst.writestr(name, blob)
    return buf.getvalue()


def test_network_kind_loads_after_import_smile_sb3_alone() -> None:
    """Importing smile_sb3 declares the built-in kinds; the module defining one loads on use."""
    import subprocess
    import sys

    code = (
        "import sys, gymnasium as gym, smile_sb3\n"
        "assert 'smile_sb3.skills.dqn' not in sys.modules\n"
        f"opts = smile_sb3.OptionSet.load({str(DATA / 'frozenlake_network.zip')!r}, "
        "gym.make('FrozenLake-v1', is_slippery=False))\n"
        "print(type(opts[0]).__module__, type(opts[0]).__name__)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=False, timeout=300)  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.split() == ["smile_sb3.skills.dqn", "NetworkOption"]


def test_unknown_option_kind_says_what_to_import(monkeypatch) -> None:
    from smile_sb3 import options as options_module

    data = (DATA / "frozenlake_network.zip").read_bytes()
    with pytest.raises(OptionsFileError, match="'my-kind'.*import the module that defines it"):
        OptionSet.from_bytes(_with_kind(data, "my-kind"))
    monkeypatch.setitem(options_module._KIND_MODULES, "my-kind", "smile_sb3.spaces")
    with pytest.raises(OptionsFileError, match="defined in smile_sb3.spaces, but importing it did"):
        OptionSet.from_bytes(_with_kind(data, "my-kind"))
    monkeypatch.setitem(options_module._KIND_MODULES, "my-kind", "no_such_module_for_a_kind")
    with pytest.raises(OptionsFileError, match="no_such_module_for_a_kind, which failed to import"):
        OptionSet.from_bytes(_with_kind(data, "my-kind"))


def test_register_option_kind_checks_its_argument() -> None:
    from smile_sb3.options import option_kind, register_option_kind

    with pytest.raises(TypeError, match="Option subclass"):
        register_option_kind(int)  # type: ignore[arg-type]

    class Clash(Option):
        kind = "tabular"

    with pytest.raises(ValueError, match="already registered"):
        register_option_kind(Clash)
    assert option_kind("tabular") is Option
