"""The numbers in the docs pages and README.md agree with the committed results files.

``scripts/render_docs.py`` renders every marked region of ``docs/**/*.md`` and ``README.md``
from ``benchmarks/results/``; these tests fail when a committed page disagrees with its results
(an experiment rewrote them, or someone edited a number by hand), and check the renderers and
the region syntax on inputs small enough to compute by hand.
"""

from __future__ import annotations

import importlib.util
import json
import logging
import shutil
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "scripts"


def _load(name: str) -> Any:
    if str(SCRIPTS) not in sys.path:
        sys.path.insert(0, str(SCRIPTS))
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


rd = sys.modules.get("render_docs") or _load("render_docs")


def _pages() -> list[Path]:
    return rd.pages(ROOT)


# --- the committed pages -------------------------------------------------------------------------
@pytest.mark.parametrize("page", _pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_committed_page_agrees_with_its_results(page: Path) -> None:
    bad = rd.check_text(page.read_text(), str(page.relative_to(ROOT)))
    assert not bad, "\n".join(map(str, bad)) + "\nrun `python scripts/render_docs.py`"


@pytest.mark.parametrize("page", _pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_rendering_is_byte_identical_on_rerun(page: Path) -> None:
    text = page.read_text()
    once = rd.render_text(text, page.name)
    assert once == text
    assert rd.render_text(once, page.name) == once


def test_the_tables_that_exist_are_rendered() -> None:
    specs = {r.spec.split()[0] for p in _pages() for r in rd.find_regions(p.read_text())}
    assert {
        "four_room.table1",
        "four_room.claims",
        "sweep.evaluation",
        "compare.table",
        "playworld.summary",
        "playworld.tasks",
        "minigrid.speed",
        "minigrid.fourrooms",
        "minigrid.events",
        "timing.wall",
        "timing.parts",
    } <= specs
    # every registered renderer is used somewhere (no dead table)
    assert set(rd.RENDERERS) <= specs
    readme = {r.spec for r in rd.find_regions((ROOT / "README.md").read_text())}
    # the README's results: Table 1, the SB3 pairs (issue 23: "README ... its numbers"), the
    # generated worlds with their command's wall time and the Playworld's bill (issue 21)
    assert readme == {
        "four_room.table1",
        "sb3.pairs",
        "generalize.readme generalize_chosen",
        "value generalize_chosen/timing.json wall_s ,.0f",
        "playworld.bill",
    }


def test_check_command_passes_on_the_checkout(capsys: pytest.CaptureFixture[str]) -> None:
    assert rd.main(["--check"]) == 0
    assert capsys.readouterr().err == ""


# --- a changed result or a hand edit fails -------------------------------------------------------
@pytest.fixture
def results_copy(tmp_path: Path) -> Path:
    out = tmp_path / "results"
    for run in ("four_room", "four_room_paper_literal"):
        (out / run).mkdir(parents=True)
        for name in ("results.json", "timing.json"):
            shutil.copy(rd.RESULTS / run / name, out / run / name)
    return out


def _edit(path: Path, key: str, value: Any) -> None:
    data = json.loads(path.read_text())
    *parents, last = key.split(".")
    node = data
    for part in parents:
        node = node[part]
    node[last] = value
    path.write_text(json.dumps(data))


def _committed_smile_cell() -> tuple[str, str]:
    """The committed Table 1 SMILe/Q mean cell, ``("**0.762**", "[0.705, 0.819]")``-shaped."""
    res = json.loads((ROOT / "benchmarks/results/four_room/results.json").read_text())
    mean = res["summary"]["ratios"]["smile"]["mean"]
    lo, hi = res["summary"]["ratios"]["smile"]["mean_ci"]
    return f"**{mean:.3f}**", f"[{lo:.3f}, {hi:.3f}]"


def _committed_wall() -> str:
    """The committed Table 1 wall time as ``timing.wall`` renders it (one decimal)."""
    wall = json.loads((ROOT / "benchmarks/results/four_room/timing.json").read_text())["wall_s"]
    return f"{wall:.1f} s"


TABLE1_PAGE = """Intro.

<!-- results:four_room.table1 -->

stale

<!-- /results -->

Wall time <!-- results:timing.wall four_room -->?<!-- /results --> in all.
"""


def test_a_changed_results_file_fails_the_check(results_copy: Path) -> None:
    page = rd.render_text(TABLE1_PAGE, "page.md", results_copy)
    mean, ci = _committed_smile_cell()
    assert f"| SMILe / Q-learning | {mean} {ci} |" in page
    assert rd.check_text(page, "page.md", results_copy) == []
    _edit(results_copy / "four_room/results.json", "summary.ratios.smile.mean", 0.5)
    _edit(results_copy / "four_room/timing.json", "wall_s", 12.34)
    bad = rd.check_text(page, "page.md", results_copy)
    wall_line = page[: page.index("Wall time")].count("\n") + 1
    assert [(m.spec, m.line) for m in bad] == [
        ("four_room.table1", 3),
        ("timing.wall four_room", wall_line),
    ]
    assert f"+| SMILe / Q-learning | **0.500** {ci}" in bad[0].diff
    new = rd.render_text(page, "page.md", results_copy)
    assert f"**0.500** {ci}" in new
    assert "Wall time <!-- results:timing.wall four_room -->12.3 s<!-- /results --> in all." in new


def test_a_hand_edited_number_fails_the_check() -> None:
    text = (ROOT / "docs/results.md").read_text()
    mean, ci = _committed_smile_cell()
    edited = text.replace(f"{mean} {ci}", f"**0.700** {ci}", 1)
    assert edited != text
    bad = rd.check_text(edited, "docs/results.md")
    assert [m.spec for m in bad] == ["four_room.table1"]
    assert "-| SMILe / Q-learning | **0.700**" in bad[0].diff


def test_check_command_names_the_stale_region(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "docs").mkdir()
    page = tmp_path / "docs/p.md"
    page.write_text("Took <!-- results:timing.wall four_room -->1 s<!-- /results -->.\n")
    assert rd.main(["--check", "--root", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "docs/p.md:1: region 'timing.wall four_room' differs" in err
    assert page.read_text().endswith("1 s<!-- /results -->.\n")  # --check changes nothing
    assert rd.main(["--root", str(tmp_path)]) == 0
    assert (
        page.read_text()
        == f"Took <!-- results:timing.wall four_room -->{_committed_wall()}<!-- /results -->.\n"
    )
    assert rd.main(["--check", "--root", str(tmp_path)]) == 0


# --- the region syntax ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("<!-- results:timing.wall four_room -->\nx\n", "has no <!-- /results -->"),
        ("a <!-- /results --> b", "without an opening marker"),
        (
            "<!-- results:value a b c -->x<!-- results:value a b c -->y<!-- /results -->",
            "before the next region",
        ),
        ("<!-- results:no.such -->x<!-- /results -->", "unknown renderer 'no.such'"),
        ("<!-- results:timing.wall -->x<!-- /results -->", "takes RUN, got []"),
        ("<!-- results:timing.wall no_such_run -->x<!-- /results -->", "not found"),
        ("t <!-- results:four_room.table1 -->x<!-- /results -->", "writes a block"),
        ("<!-- results:value four_room/timing.json nokey .1f -->x<!-- /results -->", "'nokey'"),
        ("<!-- results:timing.wall four_room -->\nx<!-- /results -->", "must start its own line"),
    ],
)
def test_malformed_regions_are_clear_errors(text: str, message: str) -> None:
    with pytest.raises(rd.RenderError, match="page.md:1") as err:
        rd.render_text(text, "page.md")
    assert message in str(err.value)


def test_markers_inside_code_fences_are_text() -> None:
    text = (
        "```markdown\n<!-- results:no.such -->x<!-- /results -->\n```\n\n"
        "~~~\n<!-- /results -->\n~~~\n"
        "After: <!-- results:timing.wall four_room -->?<!-- /results -->\n"
    )
    regions = rd.find_regions(text)
    assert [r.spec for r in regions] == ["timing.wall four_room"]
    assert rd.render_text(text).endswith(
        f"After: <!-- results:timing.wall four_room -->{_committed_wall()}<!-- /results -->\n"
    )


def test_block_regions_are_framed_by_blank_lines() -> None:
    text = "<!-- results:text scale/bench_scale.txt -->\nold\n<!-- /results -->\n"
    out = rd.render_text(text)
    body = out.split("-->", 1)[1].rsplit("<!--", 1)[0]
    assert body.startswith("\n\n```text\n# python benchmarks/bench_scale.py")
    assert body.endswith("\n```\n\n")


# --- renderers on inputs small enough to compute by hand -----------------------------------------
def _call(name: str, *data_and_args: Any) -> str:
    return rd.RENDERERS[name].render(*data_and_args)


def test_value_and_ci_renderers() -> None:
    data = {
        "a": {"mean": 0.7254, "mean_ci": [0.7, 0.75], "xs": [1, 2.5]},
        "s": {"mean": 1234.5, "ci95": [1000.0, 1500.25]},
    }
    assert _call("value", data, "f", "a.xs.1", ".2f") == "2.50"
    assert _call("value", data, "f", "a.mean", ".1%") == "72.5%"
    assert _call("ci", data, "f", "a.mean", ".3f") == "0.725 [0.700, 0.750]"
    assert _call("ci", data, "f", "s", ",.0f") == "1,234 [1,000, 1,500]"
    with pytest.raises(TypeError, match="not a number"):
        _call("value", data, "f", "a", ".1f")
    assert _call("code", {"m": {"command": "run it"}}, "f", "m.command") == "`run it`"


def test_timing_renderers_read_both_shapes() -> None:
    four_room = {
        "jobs": 2,
        "wall_s": 74.59,
        "development_s": 67.29,
        "tasks_s": 5.08,
        "task_primitive_steps_per_s": 18_467_301.7,
    }
    assert _call("timing.wall", four_room, "r") == "74.6 s"
    assert _call("timing.wall", {"wall_s": 2046.06}, "r") == "2,046 s"
    assert _call("timing.parts", four_room, "r") == (
        "74.6 s wall with 2 jobs (development 67.3 s, tasks 5.1 s; the tasks at 1.85e7 "
        "primitive steps/s)"
    )
    playworld = {
        "wall_seconds": 11.5,
        "jobs": 2,
        "per_run": [
            {"development": 2.0, "stage_two": 0.25},
            {"development": 3.0, "stage_two": 0.5},
        ],
    }
    assert _call("timing.wall", playworld, "r") == "11.5 s"
    assert _call("timing.parts", playworld, "r") == (
        "11.5 s wall with 2 jobs (development 5.0 s, stage two 0.75 s, summed over the 2 seeds)"
    )


@pytest.mark.parametrize(
    ("ratio", "below", "verdict"),
    [
        ({"mean": 0.8, "mean_ci": [0.7, 0.9]}, True, "**holds**: 0.80 [0.70, 0.90]"),
        ({"mean": 1.2, "mean_ci": [1.1, 1.3]}, True, "does not hold: 1.20 [1.10, 1.30]"),
        (
            {"mean": 0.9, "mean_ci": [0.7, 1.1]},
            True,
            "not resolved (CI spans 1): 0.90 [0.70, 1.10]",
        ),
        ({"mean": 1.2, "mean_ci": [1.1, 1.3]}, False, "**holds**: 1.20 [1.10, 1.30]"),
        ({"mean": 0.8, "mean_ci": [0.7, 0.9]}, False, "does not hold: 0.80 [0.70, 0.90]"),
    ],
)
def test_claim_verdicts_follow_the_ci(ratio: dict[str, Any], below: bool, verdict: str) -> None:
    assert rd._verdict(ratio, "mean", below) == verdict


def test_table1_renderer_on_a_tiny_result() -> None:
    def method(mean: float, mx: float) -> dict[str, Any]:
        return {
            "mean": mean,
            "mean_ci": [mean - 10, mean + 10],
            "max": mx,
            "max_ci": [mx - 100, mx + 100],
            "paper_mean": 2 * mean,
            "paper_max": 2 * mx,
        }

    def ratio(v: float) -> dict[str, Any]:
        return {
            "mean": v,
            "mean_ci": [v - 0.1, v + 0.1],
            "max": v,
            "max_ci": [v - 0.2, v + 0.2],
            "paper_mean": 1.0,
            "paper_max": 1.0,
            "per_goal_win_rate": 0.25,
        }

    res = {
        "summary": {
            "methods": {
                "q_learning": method(10_000, 20_000),
                "random": method(8_000, 16_000),
                "smile": method(5_000, 15_000),
            },
            "ratios": {"random": ratio(0.8), "smile": ratio(0.5)},
        }
    }
    table = _call("four_room.table1", res, res).splitlines()
    assert table[2] == (
        "| Q-Learning | 1.000e4 [0.999e4, 1.001e4] | 2.000e4 [1.990e4, 2.010e4] "
        "| 1.000e4 | 2.000e4 | 2.000e4 | 4.000e4 |"
    )
    assert table[5] == (
        "| SMILe / Q-learning | **0.500** [0.400, 0.600] | **0.500** [0.300, 0.700] "
        "| 0.50 [0.40, 0.60] | 0.50 [0.30, 0.70] | 1.000 | 1.000 |"
    )
    assert (
        _call("four_room.wins", res, res).splitlines()[2]
        == "| SMILe / Q-learning | 25.0% | 25.0% |"
    )


def test_compare_rules_renderer_says_a_skipped_rule() -> None:
    def summary(ratio: float) -> dict[str, Any]:
        return {"ratio_mean": ratio, "ratio_mean_ci": [ratio - 0.1, ratio + 0.1],
                "ratio_max": 1.0, "win_rate": 0.5}  # fmt: skip

    m = "minigrid:MiniGrid-Empty-6x6-v0"
    res = {
        "config": {"maps": m, "learners": "recommended", "rules": "smile,hallways"},
        "four_room": {m: {"recommended": {"summary": {"smile": summary(0.5)}}}},
        "playworld": {},
    }
    assert _call("compare.rules", res, "minigrid/compare").splitlines() == [
        f"| subgoals | {m} recommended: mean / max ratio (wins) |",
        "|---|---|",
        "| SMILe (Eq. 1-2) | 0.50 [0.40, 0.60] / 1.00 (50%) |",
        "| Hallways (oracle) | skipped |",
    ]


def test_registering_a_name_twice_is_refused() -> None:
    with pytest.raises(ValueError, match="registered twice"):
        rd.renderer("value")(lambda: "")


# --- the MkDocs hook and the docstring dialect ---------------------------------------------------
def test_mkdocs_hook_warns_about_a_stale_page(caplog: pytest.LogCaptureFixture) -> None:
    hooks = _load("mkdocs_hooks")
    page = SimpleNamespace(file=SimpleNamespace(src_uri="p.md"))
    stale = "Took <!-- results:timing.wall four_room -->1 s<!-- /results -->.\n"
    with caplog.at_level(logging.WARNING, logger="mkdocs.plugins.smile_sb3"):
        assert hooks.on_page_markdown(stale, page=page, config={}, files=None) == stale
    assert "docs/p.md:1: region 'timing.wall four_room' differs" in caplog.text
    caplog.clear()
    fresh = rd.render_text(stale)
    with caplog.at_level(logging.WARNING, logger="mkdocs.plugins.smile_sb3"):
        hooks.on_page_markdown(fresh, page=page, config={}, files=None)
    assert caplog.text == ""


def test_docstring_dialect_rewrites_rst_habits() -> None:
    griffe_ext = _load("mkdocs_griffe")
    text = (
        "Beside :meth:`transition_matrix` and :class:`~smile_sb3.OptionSet`::\n\n"
        "    code\n\n    Example:\n        >>> 1\n"
    )
    assert griffe_ext.rewrite_docstring(text) == (
        "Beside `transition_matrix` and `smile_sb3.OptionSet`:\n\n"
        "    code\n\n    Examples:\n        >>> 1\n"
    )


def test_generalize_renderers_on_a_hand_made_result() -> None:
    def rule(mean: float, saved: float, even: float | str) -> dict[str, Any]:
        return {
            "ratio_mean": mean,
            "ratio_mean_ci": [mean - 0.1, mean + 0.1],
            "ratio_max": 1.0,
            "ratio_max_ci": [0.9, 1.1],
            "maps": 2,
            "development_steps": 1000.0,
            "steps_saved_per_task": saved,
            "break_even_tasks": even,
        }

    sets = ("selection", "evaluation")
    res = {
        "config": {"rules": "smile,random"},
        "families": {
            "maze": {s: {"smile": rule(0.8, 0, 0), "random": rule(1.2, 0, 0)} for s in sets}
        },
        "verdicts": {
            "maze": {
                "mean": "does not hold",
                "max": "holds",
                "vs_betweenness": "holds",
                "vs_random": "holds",
            }
        },
        "maps": [
            {"family": "maze", "set": "evaluation", "rules": {"smile": rule(0.8, 100.0, 10.0)}},
            {"family": "maze", "set": "evaluation", "rules": {"smile": rule(0.9, 20.0, 50.0)}},
            {"family": "maze", "set": "evaluation", "rules": {"smile": rule(1.1, -5.0, "never")}},
            {"family": "maze", "set": "selection", "rules": {"smile": rule(0.5, 1e6, 0.001)}},
        ],
    }
    families = _call("generalize.families", res, "run")
    assert "| maze | selection | 2 | 0.80 [0.70, 0.90] (1.00 [0.90, 1.10]) |" in families
    assert "Random subgoals / Q mean (max)" in families and families.count("| maze |") == 2
    goals = _call("generalize.goals", res, "run")
    assert "| maze | does not hold | holds | holds | holds |" in goals
    # evaluation maps only: mean saved (100 + 20 - 5) / 3; the median break-even of the two
    # maps that save (10, 50) is the upper one
    assert "| maze | 1,000 | 38 | 2 of 3 | 50 |" in _call("generalize.bill", res, "run")
