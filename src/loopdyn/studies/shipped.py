"""A model on its way to worker processes, loaded once per process.

A :class:`NumericModel` pickles as its generated sources and C source.  Every chunk of a
sweep carries the same pickle; the first chunk a process runs unpickles it (and its first
native call loads the C library, built once per machine under ``$LOOPDYN_CACHE``), later
chunks find the loaded model in a per-process cache keyed by the pickle's digest, so a worker
neither rebuilds nor reloads per chunk.
"""
from __future__ import annotations

import hashlib
import pickle
import threading
from collections import OrderedDict

_LOADED: OrderedDict = OrderedDict()     # digest -> model, in this process
_LOCK = threading.Lock()
_KEEP = 4
loads = 0                                # models unpickled by this process (read by the tests)


class Shipped:
    """``model``, pickled (once, when first sent: a serial sweep never is) as its bytes and
    their digest."""

    def __init__(self, model):
        self.data = self.digest = None
        self._model = model

    def __getstate__(self):
        if self.data is None:
            self.data = pickle.dumps(self._model, protocol=pickle.HIGHEST_PROTOCOL)
            self.digest = hashlib.sha256(self.data).hexdigest()
        return {"data": self.data, "digest": self.digest}

    def __setstate__(self, state):
        self.data, self.digest, self._model = state["data"], state["digest"], None

    def model(self):
        """The model: the sender's own object, or this process's copy (unpickled at most once)."""
        if self._model is None:
            self._model = _load(self.digest, self.data)
        return self._model


def _load(digest, data):
    global loads
    with _LOCK:
        if digest not in _LOADED:
            model = pickle.loads(data)              # loopdyn's own bytes, pickled by Shipped
            model.symbolic                          # opened once here, shared by every design's with_params
            _LOADED[digest] = model
            loads += 1
            while len(_LOADED) > _KEEP:
                _LOADED.popitem(last=False)
        _LOADED.move_to_end(digest)
        return _LOADED[digest]


def load_count() -> int:
    """How many models this process has unpickled from a :class:`Shipped`."""
    return loads
