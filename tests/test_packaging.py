"""The built wheel ships smile_sb3.envs / smile_sb3.callbacks and no top-level envs/callbacks."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_editable_install_imports_subpackages() -> None:
    import smile_sb3.callbacks
    import smile_sb3.envs

    assert Path(smile_sb3.envs.__file__).parent.name == "envs"
    assert hasattr(smile_sb3.envs, "FourRoomEnv") and hasattr(smile_sb3.callbacks,
                                                               "DevelopmentCallback")


@pytest.mark.slow
def test_wheel_layout(tmp_path: Path) -> None:
    res = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", str(tmp_path), str(ROOT)],
        capture_output=True, text=True, check=False,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    wheel = next(tmp_path.glob("smile_sb3-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert "smile_sb3/envs/four_room.py" in names
    assert "smile_sb3/envs/playworld.py" in names
    assert "smile_sb3/callbacks/development.py" in names
    assert "smile_sb3/py.typed" in names
    for init in sorted((ROOT / "smile_sb3").rglob("__init__.py")):  # every subpackage ships
        rel = init.relative_to(ROOT).as_posix()
        if "__pycache__" not in rel:
            assert rel in names, f"{rel} is not in the wheel: add it to pyproject's packages"
    tops = {n.split("/")[0] for n in names}
    assert "envs" not in tops and "callbacks" not in tops and "tests" not in tops


_TABULAR_ONLY = """
import sys
import gymnasium as gym
import smile_sb3
from smile_sb3 import SMILe
assert "torch" not in sys.modules, "import smile_sb3 loaded torch"
agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, babbling_episodes=2,
              acquisition_episodes=5)
options = agent.develop(n_skills=1)
assert len(options) == 1
heavy = sorted(m for m in ("torch", "stable_baselines3", "sb3_contrib", "tensorboard")
               if m in sys.modules)
print("loaded:", heavy)
"""


def test_tabular_develop_does_not_import_torch() -> None:
    res = subprocess.run([sys.executable, "-c", _TABULAR_ONLY], capture_output=True, text=True,
                         check=False, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip().splitlines()[-1] == "loaded: []"


def test_lazy_public_names_still_import() -> None:
    code = ("import sys; from smile_sb3.callbacks import OptionStatsCallback; "
            "from stable_baselines3.common.callbacks import BaseCallback; "
            "assert issubclass(OptionStatsCallback, BaseCallback); "
            "import smile_sb3.callbacks as c; assert 'OptionStatsCallback' in c.__all__; "
            "print('torch' in sys.modules)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=False, timeout=300)
    assert res.returncode == 0 and res.stdout.strip() == "True", res.stderr[-2000:]
    import smile_sb3.callbacks

    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        smile_sb3.callbacks.Nope  # noqa: B018
