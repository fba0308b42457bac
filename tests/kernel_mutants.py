"""Hand-written mutants of the engine's numba kernel (``smile_sb3/engine/kernels.py``).

A Python mutation tool cannot recompile the kernels cheaply, and a numba compile of each
mutant takes seconds; so each mutant is a source-text substitution of ``kernels.py``, loaded
into a fresh module in which ``njit`` is the identity: the mutant runs as plain Python (the
same code numba compiles; ``test_kernel_mutants.py`` checks that the unmutated plain-Python
kernel gives bit for bit the compiled kernel's results), fast enough on the tests' tiny worlds.

Each :class:`Mutant` names the checks of the suite that must kill it (``killed_by``): keys of
``test_kernel_mutants.CHECKS``.
"""

from __future__ import annotations

import types
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from smile_sb3.engine import kernels

KERNEL_SOURCE = Path(kernels.__file__).read_text()

_NO_JIT = '''
def njit(*args, **kwargs):
    """The identity in place of numba's njit: the kernel runs as plain Python."""
    if args and callable(args[0]):
        return args[0]
    return lambda f: f
'''


@dataclass(frozen=True)
class Mutant:
    name: str
    old: str
    new: str
    killed_by: tuple[str, ...]

    def source(self) -> str:
        n = KERNEL_SOURCE.count(self.old)
        if n != 1:
            raise ValueError(f"mutant {self.name!r}: its text occurs {n} times in kernels.py")
        return KERNEL_SOURCE.replace(self.old, self.new)


_EXPLORE_UNIFORM = """        n = 0
        for b in range(n_act):
            if avail[o, b]:
                n += 1
        idx = int(y * n)
        for b in range(n_act):
            if avail[o, b]:
                if idx == 0:
                    return b
                idx -= 1
        return -1
"""

MUTANTS: tuple[Mutant, ...] = (
    Mutant(
        "epsilon ignored",
        "a = _choose(q, avail, o, x < eps, tie, n_prim, y)",
        "a = _choose(q, avail, o, False, tie, n_prim, y)",
        ("epsilon", "distribution"),
    ),
    Mutant(
        "exploration draws masked actions",
        _EXPLORE_UNIFORM,
        "        return int(y * n_act)\n",
        ("epsilon",),
    ),
    Mutant(
        "exploration not uniform",
        "        idx = int(y * n)\n        for b in range(n_act):\n            if avail[o, b]:",
        "        idx = int(y * y * n)\n        for b in range(n_act):\n            if avail[o, b]:",
        ("epsilon",),
    ),
    Mutant(
        "tie rule off (random ties take the first)",
        "if n_tied == 1 or tie == 2:",
        "if n_tied >= 1 or tie == 2:",
        ("ties", "distribution"),
    ),
    Mutant(
        "interruption off",
        "if interrupt and not opt_term[j, o]:",
        "if False and not opt_term[j, o]:",
        ("distribution", "exact interruption"),
    ),
    Mutant(
        "interruption on ties",
        "if q[o, a] < _max_avail(q, avail, o):",
        "if q[o, a] <= _max_avail(q, avail, o):",
        ("distribution", "exact four-room interrupt"),
    ),
    Mutant(
        "gamma^k -> gamma",
        "                    disc *= gamma\n",
        "                    disc = gamma\n",
        ("exact nested options",),
    ),
    Mutant(
        "off-by-one in option steps",
        "if max_opt > 0 and k >= max_opt:",
        "if max_opt > 0 and k > max_opt:",
        ("exact max option steps",),
    ),
    Mutant(
        "max over masked actions",
        "if avail[o, b] and q[o, b] > best:",
        "if q[o, b] > best:",
        ("exact initiation sets",),
    ),
)


def load_kernels(source: str = KERNEL_SOURCE) -> types.ModuleType:
    """``source`` (kernels.py, maybe mutated) as a fresh module whose functions are plain
    Python (``njit`` is the identity)."""
    if "from numba import njit\n" not in source:
        raise ValueError("kernels.py no longer imports njit as the mutants expect")
    module = types.ModuleType("smile_sb3_kernel_mutant")
    code = compile(source.replace("from numba import njit\n", _NO_JIT), "<kernel mutant>", "exec")
    exec(code, module.__dict__)
    return module


def plain_run_episodes(module: types.ModuleType) -> Callable[..., None]:
    """``module.run_episodes`` with NumPy's overflow warnings off (SplitMix64 wraps around
    in uint64 on purpose, as the compiled kernel does)."""
    fn = module.run_episodes

    def run(*args: Any) -> None:
        with np.errstate(over="ignore"):
            fn(*args)

    return run
