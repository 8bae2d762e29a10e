"""A disk cache of derived and compiled models.

The key is a hash of the mechanism's model-file data (which describes it completely: the
tests check that ``load(save(m))`` derives the same equations; hashed as JSON, which is
quicker to write than YAML), the parameter overrides and the loopdyn version, so a changed
model or a new release never reads a stale entry.  Entries
are pickles of :class:`~loopdyn.NumericModel` (the generated sources, rebuilt on load) that
loopdyn itself wrote under ``$LOOPDYN_CACHE`` (default ``~/.cache/loopdyn``); a damaged
entry is derived again.
"""
from __future__ import annotations

import hashlib
import json
import os
import pickle
import sys
from pathlib import Path

from .modelfile import to_data


def cache_dir() -> Path:
    return Path(os.environ.get("LOOPDYN_CACHE", Path.home() / ".cache" / "loopdyn"))


def key(mechanism, params=None) -> str:
    from .. import __version__
    text = "\n".join([__version__, sys.version, json.dumps(to_data(mechanism), default=str),
                      repr(sorted((params or {}).items()))])
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def cached_model(mechanism, params=None, progress=None, directory=None):
    """``compile(derive(mechanism), params)``, read from the cache when it holds it.

    Returns ``(model, hit)``; ``hit`` is True when the cache answered.
    """
    from ..compile import compile as compile_model
    from ..derive import derive
    folder = Path(directory) if directory is not None else cache_dir()
    path = folder / f"{mechanism.name}-{key(mechanism, params)}.pkl"
    if path.exists():
        try:
            with path.open("rb") as fh:
                return pickle.load(fh), True          # loopdyn's own file, written below
        except Exception:  # noqa: BLE001 - a damaged entry is simply rebuilt
            path.unlink(missing_ok=True)
    model = compile_model(derive(mechanism, progress=progress), params)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        with tmp.open("wb") as fh:
            pickle.dump(model, fh, protocol=pickle.HIGHEST_PROTOCOL)
        tmp.replace(path)
    except OSError:
        pass                                          # a read-only home still gets its model
    return model, False
