"""Options (skills) and option sets, with a versioned, atomic, validated file format."""

from __future__ import annotations

import hashlib
import importlib
import io
import json
import os
import tempfile
import zipfile
import zlib
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from smile_sb3.spaces import PerState, StateIndexer

__all__ = [
    "BoundedZip",
    "Option",
    "OptionSet",
    "OptionsFileError",
    "atomic_write_bytes",
    "declare_option_kind",
    "option_kind",
    "register_option_kind",
    "resolve_path",
]

FORMAT_NAME = "smile-sb3-options"
FORMAT_VERSION = 1
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


class OptionsFileError(ValueError):
    """An options file is corrupt, truncated, of another version or made for another env.

    A ``ValueError``, so ``except ValueError`` catches it too.

    Example:
        >>> try:
        ...     OptionSet.from_bytes(b"not a zip")
        ... except OptionsFileError as exc:
        ...     print("corrupt or truncated" in str(exc))
        True
    """


def resolve_path(path: str | os.PathLike[str], *, for_writing: bool) -> Path:
    """SB3's convention: ``"dir/options"`` means ``"dir/options.zip"``.

    Example:
        >>> resolve_path("runs/options", for_writing=True).as_posix()
        'runs/options.zip'
    """
    p = Path(path)
    if p.suffix == ".zip":
        return p
    if for_writing or not p.exists():
        return p.with_name(p.name + ".zip")
    return p


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically: a temp file in the same folder, fsync, rename.

    A crash leaves either the old file or the new one, never a partial file.

    Example:
        >>> import pathlib, tempfile
        >>> p = pathlib.Path(tempfile.mkdtemp()) / "x.bin"
        >>> atomic_write_bytes(p, b"abc"); p.read_bytes()
        b'abc'
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the usual file mode
        os.replace(tmp, p)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


ZIP_MAX_MEMBERS = 4096
"""Most members a zip file this package reads (options, checkpoints, tabular models) may hold."""
ZIP_MAX_MEMBER_BYTES = 256 * 2**20
"""Largest inflated size of one member (256 MiB): bounded before reading, and while reading."""
ZIP_MAX_TOTAL_BYTES = 2**30
"""Largest inflated size of all members together (1 GiB)."""


class BoundedZip:
    """A ``zipfile.ZipFile`` for reading whose members are bounded in number and size.

    The zip directory's sizes are checked on opening (:data:`ZIP_MAX_MEMBERS`,
    :data:`ZIP_MAX_MEMBER_BYTES`, :data:`ZIP_MAX_TOTAL_BYTES`) and each member is read at most
    to its declared size plus one byte, so a file that inflates to gigabytes (a zip bomb, or a
    directory that lies) is refused with one line, an :class:`OptionsFileError`, before any
    large allocation. Other errors are ``zipfile.BadZipFile`` & co., as ``zipfile`` raises them.

    Example:
        >>> buf = io.BytesIO()
        >>> with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        ...     zf.writestr("big.json", b" " * 1000)
        >>> with BoundedZip(io.BytesIO(buf.getvalue()), "f.zip", max_member_bytes=999) as zf:
        ...     pass  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        smile_sb3.options.OptionsFileError: f.zip: member big.json inflates to 1,000 bytes ...
    """

    def __init__(
        self,
        file: str | os.PathLike[str] | io.BytesIO,
        source: str,
        *,
        max_members: int | None = None,
        max_member_bytes: int | None = None,
        max_total_bytes: int | None = None,
    ) -> None:
        self.source = source
        self.max_member_bytes = (
            ZIP_MAX_MEMBER_BYTES if max_member_bytes is None else max_member_bytes
        )
        max_members = ZIP_MAX_MEMBERS if max_members is None else max_members
        max_total = ZIP_MAX_TOTAL_BYTES if max_total_bytes is None else max_total_bytes
        self.zf = zipfile.ZipFile(file)
        try:
            infos = self.zf.infolist()
            if len(infos) > max_members:
                raise self._refuse(f"holds {len(infos):,} members (the limit is {max_members:,})")
            for info in infos:
                if info.file_size > self.max_member_bytes:
                    raise self._refuse(
                        f"member {info.filename} inflates to {info.file_size:,} bytes (the "
                        f"limit is {self.max_member_bytes:,})"
                    )
            total = sum(info.file_size for info in infos)
            if total > max_total:
                raise self._refuse(
                    f"inflates to {total:,} bytes in all (the limit is {max_total:,})"
                )
        except BaseException:
            self.zf.close()
            raise

    def _refuse(self, what: str) -> OptionsFileError:
        return OptionsFileError(
            f"{self.source}: {what}: not a file smile-sb3 wrote; refusing to read it"
        )

    def __enter__(self) -> BoundedZip:
        return self

    def __exit__(self, *exc: object) -> None:
        self.zf.close()

    def namelist(self) -> list[str]:
        return self.zf.namelist()

    def read(self, name: str) -> bytes:
        """The member ``name``, read to at most its declared size (CRC checked at its end)."""
        info = self.zf.getinfo(name)
        with self.zf.open(info) as fh:
            data = fh.read(min(info.file_size, self.max_member_bytes) + 1)
        if len(data) > info.file_size:  # pragma: no cover - zipfile itself stops there
            raise self._refuse(f"member {name} inflates past its declared {info.file_size:,} bytes")
        return data

    def testzip(self) -> str | None:
        """The first member whose CRC does not match, or ``None`` (each read bounded)."""
        for name in self.zf.namelist():
            try:
                self.read(name)
            except zipfile.BadZipFile:
                return name
        return None


def _npy_bytes(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(arr), allow_pickle=False)
    return buf.getvalue()


class Option:
    """A skill ``<pi, I, beta>`` over the option set that existed before it.

    The policy chooses among ``n_actions`` actions: the primitives, then the options created
    before this one (so options call options). The option terminates (``beta = 1``) when it
    reaches ``subgoal``, and in states beyond its policy table (states it never learned about);
    elsewhere ``beta = 0``. It can start in the states of its initiation set.

    Args:
        policy: int array of shape ``(n_states,)``: the action (primitive or earlier option id
            ``n_primitive + j``) taken in each state.
        subgoal: the state id where the option terminates.
        initiation: bool array of shape ``(n_states,)``; ``None`` means every state except
            the subgoal.
        n_actions: size of the action set the policy chooses from (primitives + earlier
            options); default ``policy.max() + 1``.
        name: a readable name.
        meta: JSON-able extra information (e.g. how the option was learned).
        termination: optional bool array of shape ``(n_states,)``: extra states where
            ``beta = 1`` (e.g. where the acquisition phase learned nothing); saved with the
            option.

    Example:
        >>> import numpy as np
        >>> o = Option(policy=np.array([1, 1, 0]), subgoal=2, n_actions=2)
        >>> o.act(0), o.can_start(0), o.can_start(2), o.terminates(2)
        (1, True, False, True)
    """

    kind: ClassVar[str] = "tabular"

    def __init__(
        self,
        policy: np.ndarray | Sequence[int],
        subgoal: int,
        initiation: np.ndarray | Sequence[bool] | None = None,
        n_actions: int | None = None,
        name: str | None = None,
        meta: dict[str, Any] | None = None,
        *,
        termination: np.ndarray | Sequence[bool] | None = None,
    ) -> None:
        pol = np.asarray(policy)
        if pol.ndim != 1 or not np.issubdtype(pol.dtype, np.integer):
            raise ValueError(
                f"policy must be a 1-D integer array (one action per state), got dtype "
                f"{pol.dtype} and shape {pol.shape}"
            )
        pol = pol.astype(np.int64)
        if n_actions is None:
            n_actions = int(pol.max()) + 1 if pol.size else 1
        if pol.size and (pol.min() < 0 or pol.max() >= n_actions):
            raise ValueError(
                f"policy actions must lie in [0, n_actions={n_actions}), got range "
                f"[{pol.min()}, {pol.max()}]"
            )
        if isinstance(subgoal, (bool, np.bool_)) or not isinstance(subgoal, (int, np.integer)):
            raise TypeError(f"subgoal must be an int state id, got {subgoal!r}")
        init: np.ndarray
        if initiation is None:
            init = np.ones(pol.shape, dtype=bool)
        else:
            init = np.asarray(initiation, dtype=bool).copy()
            if init.shape != pol.shape:
                raise ValueError(
                    f"initiation must have the policy's shape {pol.shape}, got {init.shape}"
                )
        if 0 <= subgoal < init.size:
            init[subgoal] = False
        self.policy = pol
        self.subgoal = int(subgoal)
        self.initiation = init
        self.n_actions = int(n_actions)
        self.name = name if name is not None else f"to_{int(subgoal)}"
        self.meta: dict[str, Any] = dict(meta or {})
        # act() reads through a cache of the states asked (no list of n_states Python ints)
        self._policy_list: PerState = PerState.lookup(pol, int)
        self.termination: np.ndarray | None = None
        self._term_list: PerState | None = None
        self.set_termination(termination)

    def set_termination(self, termination: np.ndarray | Sequence[bool] | None) -> None:
        """Set the extra termination states (``None``: the subgoal only, the paper's ``beta``).

        Example:
            >>> import numpy as np
            >>> o = Option(np.array([1, 1, 0]), subgoal=2, n_actions=2)
            >>> o.set_termination([False, True, False]); o.terminates(1), o.terminates(0)
            (True, False)
        """
        if termination is None:
            self.termination = None
            self._term_list = None
            return
        term = np.asarray(termination, dtype=bool).copy()
        if term.shape != self.policy.shape:
            raise ValueError(
                f"termination must have the policy's shape {self.policy.shape}, got {term.shape}"
            )
        self.termination = term
        self._term_list = PerState.lookup(term, bool)

    @property
    def n_states(self) -> int:
        """Number of states the policy table covers."""
        return int(self.policy.size)

    def act(self, state: int, obs: Any = None) -> int:
        """The action the option takes in ``state`` (``obs`` is for function approximation)."""
        return self._policy_list[state]

    def terminates(self, state: int) -> bool:
        """``beta(state) == 1``: at the subgoal, beyond the policy table, or in ``termination``."""
        if state == self.subgoal or state >= self.n_states:
            return True
        return self._term_list is not None and self._term_list[state]

    def can_start(self, state: int) -> bool:
        """Whether ``state`` is in the initiation set."""
        return 0 <= state < self.n_states and bool(self.initiation[state])

    # --- serialisation -------------------------------------------------------------------
    def _payload(self) -> tuple[dict[str, Any], dict[str, bytes]]:
        meta = {
            "kind": self.kind,
            "subgoal": self.subgoal,
            "n_actions": self.n_actions,
            "name": self.name,
            "meta": self.meta,
        }
        return meta, {
            "policy.npy": _npy_bytes(self.policy),
            "initiation.npy": _npy_bytes(self.initiation),
        }

    @classmethod
    def _from_payload(cls, meta: dict[str, Any], blobs: dict[str, bytes]) -> Option:
        policy = np.load(io.BytesIO(blobs["policy.npy"]), allow_pickle=False)
        init = np.load(io.BytesIO(blobs["initiation.npy"]), allow_pickle=False)
        return cls(
            policy,
            int(meta["subgoal"]),
            init,
            int(meta["n_actions"]),
            meta.get("name"),
            meta.get("meta"),
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Option) or type(self) is not type(other):
            return NotImplemented
        return (
            self.subgoal == other.subgoal
            and self.n_actions == other.n_actions
            and np.array_equal(self.policy, other.policy)
            and np.array_equal(self.initiation, other.initiation)
            and (
                (self.termination is None and other.termination is None)
                or (
                    self.termination is not None
                    and other.termination is not None
                    and np.array_equal(self.termination, other.termination)
                )
            )
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(name={self.name!r}, subgoal={self.subgoal}, "
            f"n_actions={self.n_actions}, |I|={int(self.initiation.sum())})"
        )


_OPTION_KINDS: dict[str, type[Option]] = {"tabular": Option}
"""The registry of option kinds: ``Option.kind`` -> class. A kind registers itself where it is
defined (this module imports none of them); importing ``smile_sb3`` registers the built-in ones."""
_KIND_MODULES: dict[str, str] = {}
"""Kinds declared by name (:func:`declare_option_kind`): the module whose import registers it."""


def declare_option_kind(kind: str, module: str) -> None:
    """Declare that importing ``module`` registers the option kind ``kind``.

    For kinds whose module is costly to import (e.g. it loads torch): the first file holding
    such options imports ``module``, which registers the kind. The declaring package names the
    module; this one imports only what it is told to.

    Example:
        >>> declare_option_kind("network", "smile_sb3.skills.dqn")  # what smile_sb3.skills does
    """
    if not isinstance(kind, str) or not kind or not isinstance(module, str) or not module:
        raise TypeError(f"kind and module must be non-empty strs, got {kind!r}, {module!r}")
    _KIND_MODULES[kind] = module


def register_option_kind(cls: type[Option]) -> type[Option]:
    """Register an :class:`Option` subclass so that option files can store and load it.

    Use it as a class decorator where the subclass is defined; a file holding options of that
    kind loads once the defining module has been imported.

    Raises:
        TypeError: if ``cls`` is not an ``Option`` subclass with a string ``kind``.
        ValueError: if another class already registered that ``kind``.

    Example:
        >>> @register_option_kind
        ... class MyOption(Option):
        ...     kind = "my-option-kind"
        >>> option_kind("my-option-kind") is MyOption
        True
    """
    if not (isinstance(cls, type) and issubclass(cls, Option)):
        raise TypeError(f"register_option_kind needs an Option subclass, got {cls!r}")
    kind = getattr(cls, "kind", None)
    if not isinstance(kind, str) or not kind:
        raise TypeError(f"{cls.__qualname__}.kind must be a non-empty str, got {kind!r}")
    known = _OPTION_KINDS.get(kind)
    if known is not None and _class_name(known) != _class_name(cls):
        raise ValueError(
            f"option kind {kind!r} is already registered by {_class_name(known)}; give "
            f"{_class_name(cls)} another kind"
        )
    _OPTION_KINDS[kind] = cls
    return cls


def option_kind(kind: str, source: str = "options") -> type[Option]:
    """The class registered for ``kind``; an :class:`OptionsFileError` saying what to import.

    A kind declared with :func:`declare_option_kind` is registered by importing its module.

    Example:
        >>> option_kind("tabular") is Option
        True
    """
    cls = _OPTION_KINDS.get(kind)
    if cls is not None:
        return cls
    module = _KIND_MODULES.get(kind)
    if module is None:
        raise OptionsFileError(
            f"{source}: unknown option kind {kind!r} (known: {', '.join(sorted(_OPTION_KINDS))}): "
            "import the module that defines it (it registers the kind with "
            "smile_sb3.options.register_option_kind) before loading"
        )
    try:
        importlib.import_module(module)  # the declared module registers the kind
    except ImportError as exc:
        raise OptionsFileError(
            f"{source}: option kind {kind!r} is defined in {module}, which failed to import "
            f"({exc}): install what it needs"
        ) from exc
    cls = _OPTION_KINDS.get(kind)
    if cls is None:
        raise OptionsFileError(
            f"{source}: option kind {kind!r} is declared to be defined in {module}, but importing "
            f"it did not register the kind: import the module that defines it before loading"
        )
    return cls


def _class_name(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"


class OptionSet:
    """An ordered set of options ``O^k`` for one environment.

    Option ``j`` is action ``n_primitive + j`` of an :class:`~smile_sb3.OptionsWrapper`; its
    policy chooses among the ``n_primitive + j`` actions that existed before it.

    Args:
        n_primitive: number of primitive actions of the env (its ``Discrete`` action space).
        n_states: number of states of the env's :class:`~smile_sb3.spaces.StateIndexer`.
        indexer: the indexer's :meth:`~smile_sb3.spaces.StateIndexer.signature`, checked on load.
        options: initial options, added in order.
        env_id: the id of the env the options were developed on (``env.spec.id``; ``None``:
            unknown), stored in the file and checked by :meth:`check_env`.
        env_kwargs: that env's ``gym.make`` arguments (``env.spec.kwargs``), stored likewise.

    Example:
        >>> import numpy as np
        >>> os_ = OptionSet(n_primitive=2, n_states=3)
        >>> os_.add(Option(np.array([1, 1, 0]), subgoal=2, n_actions=2))
        >>> len(os_), os_.n_actions, os_[0].subgoal
        (1, 3, 2)
    """

    def __init__(
        self,
        n_primitive: int,
        n_states: int,
        indexer: dict[str, Any] | None = None,
        options: Sequence[Option] = (),
        env_id: str | None = None,
        env_kwargs: dict[str, Any] | None = None,
    ) -> None:
        if int(n_primitive) < 1:
            raise ValueError(f"n_primitive must be >= 1, got {n_primitive}")
        self.n_primitive = int(n_primitive)
        self.n_states = int(n_states)
        self.indexer = dict(indexer) if indexer is not None else None
        self.env_id = env_id
        self.env_kwargs = None if env_kwargs is None else dict(env_kwargs)
        self._options: list[Option] = []
        for o in options:
            self.add(o)

    @classmethod
    def for_env(cls, env: gym.Env[Any, Any], options: Sequence[Option] = ()) -> OptionSet:
        """An (empty by default) option set matching ``env``'s spaces."""
        n_prim = _primitive_count(env)
        ix = StateIndexer(env.observation_space)
        env_id, env_kwargs = env_identity(env)
        return cls(n_prim, ix.n_states, ix.signature(), options, env_id, env_kwargs)

    def add(self, option: Option) -> None:
        """Append ``option``; its policy must choose among the actions that exist now."""
        if not isinstance(option, Option):
            raise TypeError(f"option must be an Option, got {type(option).__name__}")
        if option.n_actions != self.n_actions:
            raise ValueError(
                f"option {option.name!r} chooses among {option.n_actions} actions, but this set "
                f"has {self.n_actions} (n_primitive={self.n_primitive} + {len(self)} options): "
                "an option's policy must range over the option set that existed before it"
            )
        self._options.append(option)

    @property
    def n_actions(self) -> int:
        """``n_primitive + len(self)``."""
        return self.n_primitive + len(self._options)

    @property
    def subgoals(self) -> list[int]:
        """The subgoal state of each option, in order."""
        return [o.subgoal for o in self._options]

    def __len__(self) -> int:
        return len(self._options)

    def __iter__(self) -> Iterator[Option]:
        return iter(self._options)

    def __getitem__(self, i: int) -> Option:
        return self._options[i]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, OptionSet):
            return NotImplemented
        return (
            self.n_primitive == other.n_primitive
            and self.n_states == other.n_states
            and self._options == other._options
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (
            f"OptionSet(n_primitive={self.n_primitive}, n_states={self.n_states}, "
            f"subgoals={self.subgoals})"
        )

    def prefix(self, k: int) -> OptionSet:
        """The option set ``O^k`` made of the first ``k`` options."""
        return OptionSet(
            self.n_primitive,
            self.n_states,
            self.indexer,
            self._options[:k],
            self.env_id,
            self.env_kwargs,
        )

    # --- file format ---------------------------------------------------------------------
    def to_bytes(self) -> bytes:
        """Serialise to the versioned zip format (deterministic: same set, same bytes)."""
        members: dict[str, bytes] = {}
        entries = []
        for i, opt in enumerate(self._options):
            meta, blobs = opt._payload()
            if opt.termination is not None:
                blobs["termination.npy"] = _npy_bytes(opt.termination)
            files = {}
            for name, data in sorted(blobs.items()):
                member = f"option_{i:03d}/{name}"
                members[member] = data
                files[name] = hashlib.sha256(data).hexdigest()
            meta["files"] = files
            entries.append(meta)
        manifest = {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "n_primitive": self.n_primitive,
            "n_states": self.n_states,
            "indexer": self.indexer,
            "options": entries,
        }
        if self.env_id is not None:
            manifest["env"] = {"id": self.env_id, "kwargs": self.env_kwargs or {}}
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            for name, data in [
                ("manifest.json", json.dumps(manifest, sort_keys=True, indent=1).encode())
            ]:
                zf.writestr(zipfile.ZipInfo(name, _ZIP_DATE), data, zipfile.ZIP_DEFLATED)
            for name in sorted(members):
                zf.writestr(zipfile.ZipInfo(name, _ZIP_DATE), members[name], zipfile.ZIP_DEFLATED)
        return buf.getvalue()

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write one versioned file atomically (``"x"`` becomes ``"x.zip"``); return its path."""
        p = resolve_path(path, for_writing=True)
        atomic_write_bytes(p, self.to_bytes())
        return p

    @classmethod
    def from_bytes(cls, data: bytes, source: str = "<bytes>") -> OptionSet:
        """Parse the zip format; raise :class:`OptionsFileError` if it is not a valid file."""
        try:
            with BoundedZip(io.BytesIO(data), source) as zf:
                bad = zf.testzip()
                if bad is not None:
                    raise OptionsFileError(f"{source}: member {bad} is corrupt (CRC mismatch)")
                names = set(zf.namelist())
                if "manifest.json" not in names and {"state.json", "options.zip"} <= names:
                    raise OptionsFileError(
                        f"{source} is a development checkpoint (smile-sb3 develop's "
                        "checkpoint.zip), not an options file: pass the options.zip that develop "
                        "writes next to it, or finish the run with smile-sb3 develop --resume "
                        "--out DIR (it writes DIR/options.zip); in Python, "
                        "SMILe.resume(checkpoint, env).options"
                    )
                manifest = json.loads(zf.read("manifest.json"))
                if manifest.get("format") != FORMAT_NAME:
                    raise OptionsFileError(f"{source} is not a smile-sb3 options file")
                if manifest.get("version") != FORMAT_VERSION:
                    raise OptionsFileError(
                        f"{source} has format version {manifest.get('version')}; this smile-sb3 "
                        f"reads version {FORMAT_VERSION}: upgrade smile-sb3 or re-develop"
                    )
                opts: list[Option] = []
                for i, meta in enumerate(manifest["options"]):
                    blobs = {}
                    for name, digest in meta["files"].items():
                        blob = zf.read(f"option_{i:03d}/{name}")
                        if hashlib.sha256(blob).hexdigest() != digest:
                            raise OptionsFileError(f"{source}: option {i} {name} checksum mismatch")
                        blobs[name] = blob
                    kind_cls = option_kind(meta.get("kind", "tabular"), source)
                    opt = kind_cls._from_payload(meta, blobs)
                    if "termination.npy" in blobs:
                        opt.set_termination(
                            np.load(io.BytesIO(blobs["termination.npy"]), allow_pickle=False)
                        )
                    opts.append(opt)
                made_on = manifest.get("env") or {}
                return cls(
                    manifest["n_primitive"],
                    manifest["n_states"],
                    manifest["indexer"],
                    opts,
                    made_on.get("id"),
                    made_on.get("kwargs"),
                )
        except OptionsFileError:
            raise
        except (
            zipfile.BadZipFile,
            KeyError,
            ValueError,
            TypeError,
            EOFError,
            OSError,
            zlib.error,
        ) as exc:
            raise OptionsFileError(
                f"{source} is corrupt or truncated ({type(exc).__name__}: {exc}); "
                "restore it from a checkpoint or re-run the development"
            ) from exc

    @classmethod
    def load(
        cls,
        path: str | os.PathLike[str],
        env: gym.Env[Any, Any] | None,
        *,
        match_env_id: bool = True,
    ) -> OptionSet:
        """Read an options file and check it against ``env`` (see :meth:`check_env`).

        Args:
            path: the file (``"x"`` also finds ``"x.zip"``).
            env: the (primitive-action) env the options are for; ``None`` skips the check.
            match_env_id: refuse an env whose id differs from the one the options were
                developed on (``False``: use them anyway, where the spaces fit).

        Raises:
            FileNotFoundError: no such file, or ``path`` is a folder.
            OptionsFileError: corrupt, truncated, too large, another version, or made for
                another env (another env id, different state or action counts, or
                observation space).
        """
        p = resolve_path(path, for_writing=False)
        if not p.exists():
            tried = f"{path}" if str(p) == str(path) else f"{path} (nor {p})"
            raise FileNotFoundError(
                f"options file not found: {tried}; smile-sb3 develop writes one (OUT/options.zip)"
            )
        if p.is_dir():
            hint = f": pass {p / 'options.zip'}" if (p / "options.zip").is_file() else ""
            raise FileNotFoundError(f"{path} is a folder, not an options file{hint}")
        out = cls.from_bytes(p.read_bytes(), source=str(p))
        if env is not None:
            out.check_env(env, source=str(p), match_env_id=match_env_id)
        return out

    def check_env(
        self, env: gym.Env[Any, Any], source: str = "options", *, match_env_id: bool = True
    ) -> None:
        """Raise :class:`OptionsFileError` unless these options fit ``env``.

        The spaces must fit (primitive actions, states, the observation indexer); then, where
        both the options and ``env`` know their env id (``env.spec.id``), the ids must be equal
        unless ``match_env_id=False``: CliffWalking's options would fit a 6x8 FrozenLake map's
        spaces, not its dynamics. A ``gym.make`` argument the options were developed with that
        ``env`` lacks or sets otherwise gives a warning, except those the env lists in its
        ``task_kwargs`` (Four-Room's ``goal``); an argument only ``env`` has (a goal added to a
        world developed without one) does not.

        Example:
            >>> import gymnasium as gym
            >>> options = OptionSet.for_env(gym.make("CliffWalking-v1"))
            >>> lake = gym.make("FrozenLake-v1", desc=["SFFFFFFF"] * 5 + ["FFFFFFFG"])
            >>> options.check_env(lake)  # doctest: +ELLIPSIS
            Traceback (most recent call last):
            ...
            smile_sb3.options.OptionsFileError: options were developed on CliffWalking-v1; ...
        """
        n_prim = _primitive_count(env)
        if n_prim != self.n_primitive:
            raise OptionsFileError(
                f"{source} were made for an env with {self.n_primitive} primitive actions; this "
                f"env has {n_prim}. Load them with the env they were developed on"
            )
        ix = StateIndexer(env.observation_space)
        if self.indexer is not None:
            if ix.growing and "table" in self.indexer:
                ix.load_table(self.indexer["table"])
            reason = ix.compatible(self.indexer)
            if reason is not None:
                raise OptionsFileError(f"{source} do not fit this env: {reason}")
        elif not ix.growing and ix.n_states != self.n_states:
            raise OptionsFileError(
                f"{source} have {self.n_states} states; this env has {ix.n_states}"
            )
        env_id, env_kwargs = env_identity(env)
        if match_env_id and self.env_id is not None and env_id is not None:
            if env_id != self.env_id:
                raise OptionsFileError(
                    f"{source} were developed on {self.env_id}; this env is {env_id} (the spaces "
                    "fit, the dynamics need not): load them with the env they were developed "
                    "on, or pass match_env_id=False to use them anyway"
                )
            task = set(getattr(env.unwrapped, "task_kwargs", ()))
            mine, theirs = self.env_kwargs or {}, env_kwargs or {}
            # an argument only the task env has (a goal added) sets the task, not the dynamics
            differ = sorted(
                k for k in mine if k not in task and (k not in theirs or mine[k] != theirs[k])
            )
            if differ:
                import warnings

                had = ", ".join(f"{k}={mine.get(k, '(default)')}" for k in differ)
                has = ", ".join(f"{k}={theirs.get(k, '(default)')}" for k in differ)
                warnings.warn(
                    f"{source} were developed on {self.env_id} with {had}; this env has {has}: "
                    "the options may not fit its dynamics",
                    UserWarning,
                    stacklevel=2,
                )


def _primitive_count(env: gym.Env[Any, Any]) -> int:
    space = env.action_space
    if not isinstance(space, gym.spaces.Discrete):
        raise TypeError(
            f"options need a Discrete primitive action space, got {space}; wrap the env to "
            "discretise its actions first"
        )
    return int(space.n)


def env_identity(env: gym.Env[Any, Any]) -> tuple[str | None, dict[str, Any] | None]:
    """``(env.spec.id, env.spec.kwargs)`` as JSON values, or ``(None, None)`` without a spec.

    Example:
        >>> import gymnasium as gym
        >>> env_identity(gym.make("FrozenLake-v1", is_slippery=False))
        ('FrozenLake-v1', {'is_slippery': False, 'map_name': '4x4'})
    """
    spec = getattr(env, "spec", None)
    if spec is None or not getattr(spec, "id", None):
        return None, None
    kwargs = json.loads(json.dumps(dict(spec.kwargs or {}), sort_keys=True, default=repr))
    return str(spec.id), kwargs
