# ruff: noqa: E501  (the recorded sha256 digests)
"""Every ``smile-sb3 reproduce`` experiment writes the bytes recorded here.

Issue 24 moved the experiments onto one protocol (settings, protocol, runner, stats, analysis,
report) with byte-identical results; its hashes were recorded on the code before the split
(commit 780f18d). Issue 19 (part 3) then gave the experiments' ``--engine`` both stages, and
``results.json`` the ``engines`` of each stage (``development``, ``tasks``; it had ``engine``,
the tasks' only). The hashes below are of the code after that, and after the diffusion times
moved off LAPACK (``analysis.exact_solve``: the same bits on every CPU; only the ``results.json``
of the cases with diffusion times changed, in their last digits), recorded by running this file
as a script::

    python tests/test_experiments_fingerprint.py

What they pin:

- the compiled default (``four_room``, ``four_room_paper_literal``, ``compare``, ``sweep``):
  development on the engine (``SMILe(engine="auto")``, as SMILe's default had already put it
  since issue 19 part 1), so every option file has the hash of 780f18d; only ``results.json``
  changed (its ``engines``);
- the Python path (``four_room_python``, ``four_room_python_side``: ``--engine python``):
  development on the wrappers, the streams of the results committed before the engine
  developed: option files, ``table.md`` and ``results.json`` (without its engine key) equal
  those of the code before issue 19 (commit 41ca3fd, the same arguments; checked when these
  were recorded). ``four_room_python_side``'s hashes differ from 780f18d's, where its first
  development ran on the engine (``--engine`` covered the tasks only);
- the Playworld (``playworld*``): stage one on the Python path whatever ``--engine`` says, so
  every file but ``results.json`` (its ``engines``) has the hash of 780f18d.

Each case is a tiny configuration of one experiment, run through the command line in this
process; every deterministic file it writes (``results.json``, the markdown reports, the option
files, ``fig5_timelines.json``, ...; not ``timing.json`` nor the PNG figures) is hashed.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import pytest

TINY_DEV = ["--babbling-episodes", "2", "--acquisition-episodes", "3"]
TINY_PW = [
    "--max-skills",
    "1",
    "--babbling-episodes",
    "1",
    "--acquisition-episodes",
    "2",
    "--tasks",
    "1,2",
    "--task-episodes",
    "3",
    "--development-episode-steps",
    "100",
    "--episode-step-cap",
    "100",
    "--max-option-steps",
    "20",
    "--no-progress",
]
FOUR_ROOM = ["four-room", "--goals", "3", "--seeds", "2", "--episodes", "5", "--skills", "2"]
FOUR_ROOM += ["--density-runs", "3", "--map", "10x10", "--no-figures", "--no-progress", *TINY_DEV]
CASES: dict[str, list[str]] = {
    "four_room": FOUR_ROOM,
    "four_room_paper_literal": [*FOUR_ROOM, "--paper-literal"],
    "four_room_python": [*FOUR_ROOM, "--engine", "python"],
    "four_room_python_side": [
        *FOUR_ROOM,
        "--engine",
        "python",
        "--acquisition-start",
        "uniform",
        "--initiation",
        "all",
        "--goal-set",
        "all",
    ],
    "compare": [
        "compare",
        "--rules",
        "smile,hallways",
        "--maps",
        "10x10",
        "--learners",
        "recommended",
        "--goals",
        "3",
        "--seeds",
        "2",
        "--episodes",
        "5",
        "--skills",
        "2",
        "--playworld-task-episodes",
        "3",
        "--playworld-kwargs",
        '{"max_skills": 1, "development_episode_steps": 100, "episode_step_cap": 100, '
        '"max_option_steps": 20, "tasks": [1, 2]}',
        "--no-figures",
        "--no-progress",
        *TINY_DEV,
    ],
    "sweep": [
        "sweep",
        "--maps",
        "10x10",
        "--learners",
        "smdp",
        "--epsilons",
        "0.2",
        "--terminations",
        "learned",
        "--skills",
        "flat",
        "--max-skills",
        "2",
        "--goals",
        "2",
        "--seeds",
        "2",
        "--episodes",
        "12",
        "--report-top",
        "2",
        "--no-figures",
        "--no-progress",
        *TINY_DEV,
    ],
    "playworld": ["playworld", "--seeds", "2", *TINY_PW],
    "playworld_paper_literal": ["playworld", "--seeds", "1", "--paper-literal", *TINY_PW],
    "playworld_python": ["playworld", "--seeds", "1", "--engine", "python", *TINY_PW],
}
"""``smile-sb3 reproduce`` arguments of each case (``--out`` is added)."""

SKIP = {"timing.json"}


def fingerprint(out: Path) -> dict[str, str]:
    """sha256 of every deterministic file under ``out`` (relative path -> hex digest)."""
    return {
        str(p.relative_to(out)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(out.rglob("*"))
        if p.is_file() and p.name not in SKIP and p.suffix != ".png"
    }


def run_case(name: str, out: Path) -> dict[str, str]:
    import contextlib
    import io

    from smile_sb3.cli import main

    with contextlib.redirect_stdout(io.StringIO()):
        rc = main(["reproduce", *CASES[name], "--out", str(out)])
    assert rc == 0
    return fingerprint(out)


EXPECTED: dict[str, dict[str, str]] = {
    "four_room": {
        "options/random_dev0.zip": "a07a4419165dbf05021ebc965dbbb8d888360819b847fe11241e342c5fe0b7c6",
        "options/random_dev1.zip": "32c30ce6c9c643339f49cb8ee9f52c11438d81681ca3b2519806ea24c99484c6",
        "options/smile_dev0.zip": "9217e140fd222434958d94242f02b66c911aef948f3ed6824de5114af099682f",
        "options/smile_dev1.zip": "f51f59de1377521ba3c7d781af847e7fb48305f933cd11f6434642b18a937264",
        "results.json": "45f62a08544dcb2aa8399d06e7c6b7c92570393b507d4394c0ef7e6f4bf6d8ea",
        "table.md": "b80489b7e349925844b2e28590d851f6e37ef8ea23d7ef530caf19052e7775ad",
    },
    "four_room_paper_literal": {
        "options/random_dev0.zip": "ceba0dde6e8f97757f27f76d2b3c050d82d51d63956ccb862c8fd471f7420d15",
        "options/random_dev1.zip": "bac9e5410f95a34ff35d57a260eca2353d9e84964300615bcf3ca300a21b08bc",
        "options/smile_dev0.zip": "4729e2600546e6ab5cdcd50ebba7e28bd376d19224158ad41b52a029986e87e1",
        "options/smile_dev1.zip": "6fd5d085df9df10aa9c133d6ca493341b83d82d5c409f150aeb82a0e463c69f1",
        "results.json": "8a4d6ec9ab0f69c914728b6c2e7cb0f9fc29ff60df84925e557c86d6cb1ddfa9",
        "table.md": "69481955aa85205c7668e9f987e4078a8b8f7be6559a5316cc7a1ca54298fb40",
    },
    "four_room_python": {
        "options/random_dev0.zip": "a4e8aedb2fc38786d711c81cacba95f907d46292e4bde93f5673301c0b1816e3",
        "options/random_dev1.zip": "8eb9dfe0b94b4c47f5b09aeb68ba2aa457117da10a10e6cdc699840bf997046b",
        "options/smile_dev0.zip": "a5a1f57457b7da4792270fbb98743c3315269d2da596b5a18e5184a3d98b4038",
        "options/smile_dev1.zip": "e41e9c795dca4b652605bd7889e3818a045bb20ab0bc90a863043a81cd823206",
        "results.json": "0c03b768d8823ea3eeb72622e7717795e69c63b454f8405b3fe8d297f49a291a",
        "table.md": "c65561be7dc1bea1a3ce2bd8fcc911897039b7170014bd284d8f8745cad61605",
    },
    "four_room_python_side": {
        "options/random_dev0.zip": "8ccbb16497872eeb8dfccca98e3f00c2b7387a03fa91c047fdb4d63762709db9",
        "options/random_dev1.zip": "c89bb9827b00c6cba3a16a7530c068c768b9a72a953828d38b5434a9a7c85ee4",
        "options/smile_dev0.zip": "ff312ec6c63f0479a4bf49db7b45dc2e49da31c665b8070248eaff1ae74da949",
        "options/smile_dev1.zip": "666b3369c4b59d8076dd2f920cc70dbb927a0ad351dde99cf8c7355f5417b03a",
        "results.json": "0ef858650f4046f5a46de010b0ee842605377adae83be8060fa65255fb773dc2",
        "table.md": "ecd0f8f089ba7d917891e24a11231b792c0b508d13563e736b946852e7e2bc36",
    },
    "compare": {
        "options/10x10_hallways_dev0.zip": "efd42f1f1401d66367bee9833b8fb776eb017c004a6e39058aec972f50472fb5",
        "options/10x10_hallways_dev1.zip": "fa495a73a9de004923e6ac5c8eac854500dc980c8d16200da376d5e67e39110f",
        "options/10x10_smile_dev0.zip": "4729e2600546e6ab5cdcd50ebba7e28bd376d19224158ad41b52a029986e87e1",
        "options/10x10_smile_dev1.zip": "6fd5d085df9df10aa9c133d6ca493341b83d82d5c409f150aeb82a0e463c69f1",
        "results.json": "65c4911a3670ba7505c01812b35005e20519938dbacef01900066cef9b857da6",
        "table.md": "45be37d6636c70b51f36c2c66691fb70d576aebf19992c70a1ec7354c5ccc01a",
    },
    "sweep": {
        "breakdown.md": "4eac3f228a50c14a6f7c488995db72e72608aa8cc5a85c7e8f0883196391cf83",
        "results.json": "33f3511af1f72829d41b1c549e53ca71a6c4ed1ffeec3590d42c34d0c40b77a0",
        "table.md": "a5f75be307d02c57aa12b8daa43b051f8755c49eb56a0622773e731adc231a3b",
    },
    "playworld": {
        "curves.npz": "29c9c8bb63646b34d73f417015d556af1d11e666756b463e9bb9eb125df71683",
        "fig5_timelines.json": "72c80090cdfee88b4134fb3d2a8af21f8a3218be8bb25c050dbaf2ad20d3144e",
        "results.json": "e067748f300344ed9e7ee98f29278a646a52694b78657ea7313da300724f3ab2",
        "seed_0/options.zip": "42ec9ce823cd10c398102a263344ae0ba50d04159ced2a5db1173af710e2ab2b",
        "seed_1/options.zip": "0aef3ecfe012ed078ae969c8c70b09c693cf9d990de68d24020baff6286f0813",
        "summary.md": "e54ea485857b117b54b2f051fec8de97c48329154fcc66f241133a93fc87dc0c",
    },
    "playworld_paper_literal": {
        "curves.npz": "fac1d64a579c3f97a21a5f6394dba006c05d17314904bdc97ed0d7868d0acc22",
        "fig5_timelines.json": "1d67b6afc5a1244cc9f510469aa0f499b8c2a839800e54f82423f81495d56e1b",
        "results.json": "3b09c126d4e2132bd5f4b711d3309344e92b1988252cb1cc349f359804e01e72",
        "seed_0/options.zip": "42ec9ce823cd10c398102a263344ae0ba50d04159ced2a5db1173af710e2ab2b",
        "summary.md": "891a9b1f2193325e7da1dfa7a872c554741707b6bdbf3e3c08c0713e85416184",
    },
    "playworld_python": {
        "curves.npz": "fac1d64a579c3f97a21a5f6394dba006c05d17314904bdc97ed0d7868d0acc22",
        "fig5_timelines.json": "1d67b6afc5a1244cc9f510469aa0f499b8c2a839800e54f82423f81495d56e1b",
        "results.json": "b46c671ccb904f71d9e0807189668b4986fc7b68795df329050bf1c92f07d211",
        "seed_0/options.zip": "42ec9ce823cd10c398102a263344ae0ba50d04159ced2a5db1173af710e2ab2b",
        "summary.md": "891a9b1f2193325e7da1dfa7a872c554741707b6bdbf3e3c08c0713e85416184",
    },
}
"""Recorded after issue 19 part 3 and exact_solve (see the module docstring)."""


@pytest.mark.parametrize("name", list(CASES))
def test_reproduce_writes_the_recorded_bytes(name, tmp_path, monkeypatch, capsys) -> None:
    got = run_case(name, tmp_path / name)
    assert set(got) == set(EXPECTED[name]), f"{name}: files written changed"
    assert got == EXPECTED[name]


if __name__ == "__main__":
    import json
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        hashes = {name: run_case(name, Path(tmp) / name) for name in CASES}
    json.dump(hashes, sys.stdout, indent=1)
    print()
