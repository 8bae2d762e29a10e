"""A disk cache of derived and compiled models (part of the compilation layer).

The key is a hash of a canonical text of the :class:`~loopdyn.Mechanism` (its fields in order,
expressions as ``sympy.srepr``), the loopdyn version, a digest of every
source file of the installed package (``.py``, ``.c``, ``.h``, ``.yaml``: an edited derivation or
code generator never serves old equations) and the Python, SymPy and NumPy versions (the
marshalled code and the derived expressions depend on them).  Entries are pickles of
:class:`~loopdyn.NumericModel` (the generated sources, rebuilt on load) that loopdyn itself wrote
under ``$LOOPDYN_CACHE`` (default ``~/.cache/loopdyn``); a damaged entry is derived again.
Parameters are run-time values of the generated code: one entry serves every design, other
values through :meth:`~loopdyn.NumericModel.with_params`.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import os
import pickle
import re
import sys
from pathlib import Path

import numpy as np
import sympy as sp

_SOURCE_SUFFIXES = (".py", ".c", ".h", ".yaml")


def cache_dir() -> Path:
    return Path(os.environ.get("LOOPDYN_CACHE", Path.home() / ".cache" / "loopdyn"))


def key(mechanism, params=None) -> str:
    from . import __version__
    text = "\n".join([__version__, source_digest(package_root()), sys.version, sp.__version__, np.__version__,
                      canonical(mechanism), repr(sorted((str(k), float(v)) for k, v in (params or {}).items()))])
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def canonical(obj) -> str:
    """A deterministic text of a description (dataclasses, transforms, SymPy objects, containers):
    equal descriptions give equal texts in every process, whatever the hash seed."""
    if isinstance(obj, (sp.Basic, sp.MatrixBase)):
        return sp.srepr(obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        fields = (f"{f.name}={canonical(getattr(obj, f.name))}" for f in dataclasses.fields(obj))
        return f"{type(obj).__name__}({', '.join(fields)})"
    if hasattr(obj, "__slots__") and not isinstance(obj, (str, bytes)):      # Transform
        return f"{type(obj).__name__}({', '.join(canonical(getattr(obj, s)) for s in obj.__slots__)})"
    if isinstance(obj, dict):                          # insertion order is part of the description
        return "{" + ", ".join(f"{canonical(k)}: {canonical(v)}" for k, v in obj.items()) + "}"
    if isinstance(obj, (list, tuple)):
        return "[" + ", ".join(map(canonical, obj)) + "]"
    return repr(obj)            # numbers, strings, None (anything else at worst misses the cache)


def package_root() -> Path:
    return Path(__file__).resolve().parent


@functools.lru_cache(maxsize=None)
def source_digest(root: Path) -> str:
    """A digest of every source file under ``root`` (relative paths and bytes, sorted by path)."""
    h = hashlib.sha256()
    for path in sorted(p for p in Path(root).rglob("*") if p.suffix in _SOURCE_SUFFIXES and p.is_file()):
        h.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def cached_model(mechanism, params=None, progress=None, directory=None):
    """``compile(derive(mechanism))``, read from the cache when it holds it, with the ``params``
    overrides applied by :meth:`~loopdyn.NumericModel.with_params`.  On a miss the C runtime of
    the model's dimensions starts compiling as soon as the derivation knows them
    (:func:`loopdyn.native.library.prepare`), for the native library built next.

    Returns ``(model, hit)``; ``hit`` is True when the cache answered.
    """
    from .compile import compile as compile_model
    from .derive import derive
    folder = Path(directory) if directory is not None else cache_dir()
    label = re.sub(r"[^\w-]", "_", mechanism.name)[:40]        # the name is the user's text: no path in it
    path = folder / f"{label}-{key(mechanism)}.pkl"
    model, hit = _read(path), True
    if model is None:
        from .native.library import prepared
        with prepared() as dimensions:      # the C runtime compiles on another core meanwhile
            model, hit = compile_model(derive(mechanism, progress=progress, dimensions=dimensions)), False
        _write(path, model)
    return (model.with_params(params) if params else model), hit


def _read(path):
    if not path.exists():
        return None
    try:
        with path.open("rb") as fh:
            return pickle.load(fh)                    # loopdyn's own file, written by _write
    except Exception:  # noqa: BLE001 - a damaged entry is simply rebuilt
        path.unlink(missing_ok=True)
        return None


def _write(path, model):
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        with tmp.open("wb") as fh:
            pickle.dump(model, fh, protocol=pickle.HIGHEST_PROTOCOL)
        tmp.replace(path)
    except OSError:
        pass                                          # a read-only home still gets its model
