"""Option / OptionSet and the options file: the behaviour their docstrings state, on three-state
examples (found unchecked by mutation testing: benchmarks/mutation.py, module ``options``)."""

from __future__ import annotations

import io
import json
import os
import re
import sys
import types
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from smile_sb3.options import (
    Option,
    OptionSet,
    OptionsFileError,
    atomic_write_bytes,
    declare_option_kind,
    option_kind,
    register_option_kind,
    resolve_path,
)


def _opt(**kw: object) -> Option:
    args: dict[str, object] = {"policy": np.array([1, 1, 0]), "subgoal": 2, "n_actions": 2}
    args.update(kw)
    return Option(**args)  # type: ignore[arg-type]


# --------------------------------------------------------------------------------- Option
def test_policy_must_be_1d_integers() -> None:
    for bad in (np.array([0.0, 1.0]), np.zeros((2, 2), dtype=np.int64)):
        with pytest.raises(ValueError, match="policy must be a 1-D integer array"):
            Option(bad, subgoal=0)
    o = Option(np.array([0, 1, 3], dtype=np.int32), subgoal=0)
    assert o.policy.dtype == np.int64
    assert o.n_actions == 4  # default: policy.max() + 1
    assert Option(np.zeros(0, dtype=np.int64), subgoal=0).n_actions == 1  # empty policy


@pytest.mark.parametrize("policy", [[-1, 0], [0, 2]])
def test_policy_actions_in_range(policy: list[int]) -> None:
    with pytest.raises(ValueError, match=r"policy actions must lie in \[0, n_actions=2\)"):
        Option(np.array(policy), subgoal=0, n_actions=2)
    assert Option(np.array([0, 1]), subgoal=0, n_actions=2).n_actions == 2  # the top action


@pytest.mark.parametrize("subgoal", [True, np.bool_(False), 1.0, "1", None])
def test_subgoal_must_be_an_int(subgoal: object) -> None:
    with pytest.raises(TypeError, match="subgoal must be an int state id"):
        _opt(subgoal=subgoal)
    assert _opt(subgoal=np.int64(1)).subgoal == 1


def test_initiation_default_and_copy() -> None:
    o = _opt()
    assert o.initiation.tolist() == [True, True, False]  # every state but the subgoal
    init = np.array([True, False, True])
    o = _opt(initiation=init)
    assert o.initiation.tolist() == [True, False, False]  # the subgoal removed...
    assert init.tolist() == [True, False, True]  # ...from a copy
    with pytest.raises(ValueError, match=r"initiation must have the policy's shape \(3,\)"):
        _opt(initiation=[True, True])
    far = _opt(subgoal=7)  # beyond the table: nothing removed, and it terminates there
    assert far.initiation.tolist() == [True, True, True]
    assert far.terminates(7) and far.terminates(3) and not far.terminates(2)


def test_name_meta_and_repr() -> None:
    o = _opt()
    assert o.name == "to_2" and o.meta == {}
    meta = {"how": "hand"}
    o = _opt(name="x", meta=meta)
    meta["how"] = "changed"
    assert o.name == "x" and o.meta == {"how": "hand"}
    assert repr(_opt()) == "Option(name='to_2', subgoal=2, n_actions=2, |I|=2)"
    assert o.n_states == 3


def test_act_terminates_can_start() -> None:
    o = _opt()
    assert [o.act(s) for s in range(3)] == [1, 1, 0]
    assert [o.terminates(s) for s in range(4)] == [False, False, True, True]
    assert [o.can_start(s) for s in (-1, 0, 1, 2, 3)] == [False, True, True, False, False]


def test_set_termination() -> None:
    o = _opt(termination=[True, False, False])
    assert o.termination is not None and o.termination.tolist() == [True, False, False]
    assert o.terminates(0) and not o.terminates(1)
    o.set_termination(None)
    assert o.termination is None and not o.terminates(0)
    with pytest.raises(ValueError, match=r"termination must have the policy's shape \(3,\)"):
        o.set_termination([True])
    term = np.array([False, True, False])
    o.set_termination(term)
    term[1] = False
    assert o.terminates(1)  # a copy


def test_equality() -> None:
    assert _opt() == _opt()
    assert _opt() != _opt(subgoal=1)
    assert _opt() != _opt(n_actions=3)
    assert _opt() != _opt(policy=np.array([1, 0, 0]))
    assert _opt() != _opt(initiation=[True, False, False])
    t = [False, True, False]
    assert _opt(termination=t) == _opt(termination=t)
    assert _opt(termination=t) != _opt()
    assert _opt() != _opt(termination=t)
    assert _opt(termination=t) != _opt(termination=[True, True, False])
    assert _opt() != "option" and _opt().__eq__("option") is NotImplemented
    with pytest.raises(TypeError):
        hash(_opt())


def test_subclass_is_not_equal_to_the_base() -> None:
    class Other(Option):
        kind = "other-test-kind"

    o = Other(np.array([1, 1, 0]), 2, n_actions=2)
    assert o.__eq__(_opt()) is NotImplemented and o != _opt()


# --------------------------------------------------------------------------------- paths
def test_resolve_path(tmp_path: Path) -> None:
    assert resolve_path(tmp_path / "a.zip", for_writing=False) == tmp_path / "a.zip"
    assert resolve_path(tmp_path / "a", for_writing=False) == tmp_path / "a.zip"  # absent
    (tmp_path / "a").write_bytes(b"")
    assert resolve_path(tmp_path / "a", for_writing=False) == tmp_path / "a"  # exists
    assert resolve_path(tmp_path / "a", for_writing=True) == tmp_path / "a.zip"


def test_atomic_write_makes_folders_and_leaves_no_temp(tmp_path: Path) -> None:
    p = tmp_path / "new" / "dir" / "f.bin"
    atomic_write_bytes(p, b"one")
    atomic_write_bytes(p, b"two")
    assert p.read_bytes() == b"two"
    assert os.listdir(p.parent) == ["f.bin"]


# --------------------------------------------------------------------------------- kinds
def test_declare_option_kind_checks_its_arguments() -> None:
    for kind, module in (("", "m"), ("k", ""), (1, "m"), ("k", None)):
        with pytest.raises(TypeError, match="kind and module must be non-empty strs"):
            declare_option_kind(kind, module)  # type: ignore[arg-type]


def test_register_option_kind_rules() -> None:
    with pytest.raises(TypeError, match="needs an Option subclass"):
        register_option_kind(int)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="needs an Option subclass"):
        register_option_kind(_opt())  # type: ignore[arg-type]

    class NoKind(Option):
        kind = ""  # type: ignore[misc]

    with pytest.raises(TypeError, match=r"NoKind.kind must be a non-empty str, got ''"):
        register_option_kind(NoKind)

    class Taken(Option):
        kind = "tabular"

    with pytest.raises(ValueError, match="option kind 'tabular' is already registered by"):
        register_option_kind(Taken)
    assert option_kind("tabular") is Option
    assert register_option_kind(Option) is Option  # the same class again is fine


def test_option_kind_through_a_declared_module(monkeypatch: pytest.MonkeyPatch) -> None:
    from smile_sb3 import options as mod

    monkeypatch.setattr(mod, "_OPTION_KINDS", dict(mod._OPTION_KINDS))
    monkeypatch.setattr(mod, "_KIND_MODULES", {})
    with pytest.raises(OptionsFileError, match=r"f.zip: unknown option kind 'nope' \(known: "):
        option_kind("nope", "f.zip")
    declare_option_kind("gone", "smile_sb3_no_such_module_xyz")
    with pytest.raises(OptionsFileError, match="defined in smile_sb3_no_such_module_xyz, which"):
        option_kind("gone")

    lazy = types.ModuleType("smile_sb3_test_lazy_kind")
    monkeypatch.setitem(sys.modules, "smile_sb3_test_lazy_kind", lazy)
    declare_option_kind("lazy", "smile_sb3_test_lazy_kind")
    with pytest.raises(OptionsFileError, match="did not register the kind"):
        option_kind("lazy")

    class Lazy(Option):
        kind = "lazy"

    # a module that registers on import: simulate by registering, then asking
    register_option_kind(Lazy)
    assert option_kind("lazy") is Lazy


# --------------------------------------------------------------------------------- OptionSet
def test_option_set_structure() -> None:
    with pytest.raises(ValueError, match="n_primitive must be >= 1, got 0"):
        OptionSet(0, 3)
    s = OptionSet(2, 3, indexer={"kind": "x"})
    assert s.n_actions == 2 and len(s) == 0 and s.subgoals == []
    with pytest.raises(TypeError, match="option must be an Option, got str"):
        s.add("o")  # type: ignore[arg-type]
    a = _opt()
    s.add(a)
    b = Option(np.array([2, 0, 0]), subgoal=0, n_actions=3)
    s.add(b)
    assert s.n_actions == 4 and len(s) == 2 and s.subgoals == [2, 0]
    assert list(s) == [a, b] and s[1] is b
    with pytest.raises(ValueError, match=r"chooses among 2 actions, but this set has 4"):
        s.add(_opt())
    assert repr(s) == "OptionSet(n_primitive=2, n_states=3, subgoals=[2, 0])"
    p = s.prefix(1)
    assert p.subgoals == [2] and p.indexer == {"kind": "x"} and p.n_states == 3
    assert len(s) == 2  # prefix does not touch the set


def test_option_set_equality() -> None:
    s = OptionSet(2, 3, options=[_opt()])
    assert s == OptionSet(2, 3, options=[_opt()])
    assert s != OptionSet(2, 4, options=[_opt()])
    assert s != OptionSet(2, 3)
    assert OptionSet(2, 3) != OptionSet(3, 3)
    assert s.__eq__(3) is NotImplemented
    with pytest.raises(TypeError):
        hash(s)


def test_file_round_trip_keeps_everything(tmp_path: Path) -> None:
    o = _opt(name="first", meta={"a": [1, 2]}, termination=[True, False, False])
    s = OptionSet(2, 3, indexer=None, options=[o, Option(np.array([2, 0, 1]), 0, n_actions=3)])
    back = OptionSet.load(s.save(tmp_path / "o"), None)
    assert back == s and back.indexer is None
    assert back[0].name == "first" and back[0].meta == {"a": [1, 2]}
    assert back[0].termination is not None and back[0].termination.tolist() == [1, 0, 0]
    assert back[1].termination is None
    assert back[0].initiation.tolist() == o.initiation.tolist()
    with zipfile.ZipFile(tmp_path / "o.zip") as zf:
        names = zf.namelist()
        manifest = json.loads(zf.read("manifest.json"))
    assert names[0] == "manifest.json"
    assert "option_000/termination.npy" in names and "option_001/termination.npy" not in names
    assert manifest["format"] == "smile-sb3-options" and manifest["version"] == 1
    assert manifest["n_primitive"] == 2 and manifest["n_states"] == 3
    assert manifest["options"][0]["kind"] == "tabular"


def _rewrite(data: bytes, edit: object) -> bytes:
    src = zipfile.ZipFile(io.BytesIO(data))
    members = {n: src.read(n) for n in src.namelist()}
    edit(members)  # type: ignore[operator]
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as zf:
        for n, d in members.items():
            zf.writestr(n, d)
    return out.getvalue()


def test_from_bytes_errors() -> None:
    good = OptionSet(2, 3, options=[_opt()]).to_bytes()

    def manifest(**kw: object) -> object:
        def edit(m: dict[str, bytes]) -> None:
            d = json.loads(m["manifest.json"])
            d.update(kw)
            m["manifest.json"] = json.dumps(d).encode()

        return edit

    with pytest.raises(OptionsFileError, match="x.zip is not a smile-sb3 options file"):
        OptionSet.from_bytes(_rewrite(good, manifest(format="other")), "x.zip")
    with pytest.raises(OptionsFileError, match="format version 2; this smile-sb3 reads version 1"):
        OptionSet.from_bytes(_rewrite(good, manifest(version=2)))

    def swap(m: dict[str, bytes]) -> None:
        m["option_000/policy.npy"] = m["option_000/initiation.npy"]

    with pytest.raises(OptionsFileError, match="option 0 policy.npy checksum mismatch"):
        OptionSet.from_bytes(_rewrite(good, swap))

    def checkpoint(m: dict[str, bytes]) -> None:
        m.clear()
        m["state.json"] = b"{}"
        m["options.zip"] = good

    with pytest.raises(OptionsFileError, match="is a development checkpoint"):
        OptionSet.from_bytes(_rewrite(good, checkpoint))
    with pytest.raises(OptionsFileError, match=r"corrupt or truncated \(BadZipFile"):
        OptionSet.from_bytes(b"PK not really")


def test_load_missing_and_folder(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="options file not found"):
        OptionSet.load(tmp_path / "none", None)
    (tmp_path / "d").mkdir()
    (tmp_path / "d.zip").mkdir()
    with pytest.raises(FileNotFoundError, match=r"is a folder, not an options file$"):
        OptionSet.load(tmp_path / "d.zip", None)
    OptionSet(2, 3).save(tmp_path / "d.zip" / "options")
    with pytest.raises(FileNotFoundError, match=r"is a folder.*: pass .*options.zip"):
        OptionSet.load(tmp_path / "d.zip", None)


def test_check_env() -> None:
    env = gym.make("FrozenLake-v1")  # Discrete(16) states, Discrete(4) actions
    OptionSet(4, 16).check_env(env)  # no indexer saved: the state count decides
    with pytest.raises(OptionsFileError, match="f have 10 states; this env has 16"):
        OptionSet(4, 10).check_env(env, source="f")
    with pytest.raises(OptionsFileError, match="with 3 primitive actions; this env has 4"):
        OptionSet(3, 16).check_env(env)
    OptionSet.for_env(env).check_env(env)
    other = OptionSet.for_env(gym.make("FrozenLake-v1", map_name="8x8"))
    with pytest.raises(OptionsFileError, match="do not fit this env"):
        other.check_env(env)
    box = gym.make("CartPole-v1")
    with pytest.raises(TypeError, match="options need a Discrete primitive action space"):
        OptionSet(2, 3).check_env(gym.make("Pendulum-v1"))
    with pytest.raises(TypeError, match="Discrete primitive action space"):
        OptionSet.for_env(gym.make("Pendulum-v1"))
    assert box.action_space.n == 2  # type: ignore[attr-defined]


def test_for_env_matches_the_env() -> None:
    s = OptionSet.for_env(gym.make("FrozenLake-v1"), [Option(np.zeros(16, np.int64), 3, None, 4)])
    assert s.n_primitive == 4 and s.n_states == 16 and s.indexer is not None and len(s) == 1


def test_masks_given_as_0_1_are_bools_and_subgoal_0() -> None:
    o = _opt(initiation=[1, 1, 0], termination=[0, 1, 0])
    assert o.initiation.dtype == bool and o.termination is not None
    assert o.termination.dtype == bool
    z = _opt(subgoal=0)
    assert z.initiation.tolist() == [False, True, True] and not z.can_start(0)


def test_one_primitive_is_enough() -> None:
    assert OptionSet(1, 3).n_actions == 1


def test_n_actions_survive_a_round_trip_when_the_policy_uses_fewer(tmp_path: Path) -> None:
    s = OptionSet(2, 3, options=[_opt(), Option(np.array([0, 1, 0]), 0, n_actions=3)])
    back = OptionSet.load(s.save(tmp_path / "o"), None)
    assert back[1].n_actions == 3 and back == s


def test_save_and_load_paths(tmp_path: Path) -> None:
    (tmp_path / "o").write_bytes(b"something else")
    written = OptionSet(2, 3).save(tmp_path / "o")
    assert written == tmp_path / "o.zip" and (tmp_path / "o").read_bytes() == b"something else"
    (tmp_path / "o").unlink()
    (tmp_path / "o.zip").rename(tmp_path / "plain")
    assert OptionSet.load(tmp_path / "plain", None) == OptionSet(2, 3)  # no .zip: read as is


def test_load_errors_name_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"garbage")
    with pytest.raises(OptionsFileError, match=rf"^{re.escape(str(bad))} is corrupt"):
        OptionSet.load(bad, None)
    good = OptionSet.for_env(gym.make("FrozenLake-v1")).save(tmp_path / "fl")
    with pytest.raises(OptionsFileError, match=rf"^{re.escape(str(good))} were made for"):
        OptionSet.load(good, gym.make("Taxi-v4"))


def test_options_without_kind_load_as_tabular_and_unknown_kinds_name_the_file() -> None:
    data = OptionSet(2, 3, options=[_opt()]).to_bytes()

    def drop_kind(m: dict[str, bytes]) -> None:
        d = json.loads(m["manifest.json"])
        del d["options"][0]["kind"]
        m["manifest.json"] = json.dumps(d).encode()

    assert OptionSet.from_bytes(_rewrite(data, drop_kind))[0] == _opt()

    def other_kind(m: dict[str, bytes]) -> None:
        d = json.loads(m["manifest.json"])
        d["options"][0]["kind"] = "no-such-kind"
        m["manifest.json"] = json.dumps(d).encode()

    with pytest.raises(OptionsFileError, match="^f.zip: unknown option kind 'no-such-kind'"):
        OptionSet.from_bytes(_rewrite(data, other_kind), "f.zip")


def test_a_zip_without_manifest_is_corrupt_not_a_checkpoint() -> None:
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as zf:
        zf.writestr("other.txt", b"x")
    with pytest.raises(OptionsFileError, match=r"corrupt or truncated \(KeyError"):
        OptionSet.from_bytes(out.getvalue())


class _Evil:
    ran = False

    def __reduce__(self) -> tuple[object, tuple[()]]:
        return (_Evil._run, ())

    @staticmethod
    def _run() -> int:
        _Evil.ran = True
        return 0


@pytest.mark.parametrize("member", ["policy.npy", "initiation.npy", "termination.npy"])
def test_a_pickled_array_in_a_file_is_refused_unread(member: str) -> None:
    import hashlib

    data = OptionSet(2, 3, options=[_opt(termination=[False, True, False])]).to_bytes()
    buf = io.BytesIO()
    np.save(buf, np.array([_Evil()], dtype=object), allow_pickle=True)
    blob = buf.getvalue()

    def plant(m: dict[str, bytes]) -> None:
        m[f"option_000/{member}"] = blob
        d = json.loads(m["manifest.json"])
        d["options"][0]["files"][member] = hashlib.sha256(blob).hexdigest()
        m["manifest.json"] = json.dumps(d).encode()

    _Evil.ran = False
    with pytest.raises(OptionsFileError, match="corrupt or truncated"):
        OptionSet.from_bytes(_rewrite(data, plant))
    assert not _Evil.ran  # never unpickled
