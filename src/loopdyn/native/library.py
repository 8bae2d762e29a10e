"""Build a model's C source into a shared library, cache it on disk, and call it.

The library is built with the system C compiler (``$CC``, default ``cc``) at first use and
kept under the model cache (``$LOOPDYN_CACHE/native``) keyed by a hash of its source, so a
second process loads it in milliseconds.  Its runtime half is an object of the dimensions alone,
cached there too and started by :func:`prepare` while the model is still being derived.  Where
there is no compiler, or ``LOOPDYN_NATIVE=0``, :func:`native` returns None and every algorithm
runs its NumPy path.  Arrays cross the boundary as pointers to C-contiguous float64 / int32
buffers (ctypes), or, for one evaluation at a time, through the extension module of
:meth:`Library.single`.
"""
from __future__ import annotations

import atexit
import contextlib
import copy
import ctypes
import functools
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from importlib import resources
from pathlib import Path

import numpy as np

from ..cache import cache_dir
from ..errors import LoopdynError, SingularConfigurationError
from .codegen import SPARSE_MIN_N, UNITS_END, has_lanes, runtime_of, runtime_unit, sparse_shape
from .threads import cores, thread_count

# The machine's instruction scheduling, and sqrt without errno: the same arithmetic bit for bit (no
# other instructions are allowed), faster (2RSS+PPaP, one thread: inverse dynamics 1.07 -> 0.94 µs
# per sample, the RHS 1.64 -> 1.45 µs, 1 s of simulation 9.1 -> 8.1 ms, the C build no slower);
# left out for a compiler that rejects them.
TUNING = ["-mtune=native", "-fno-math-errno"]
# LD_THREADS: the batched drivers split their samples over threads (runtime.c; the exported C has none)
FLAGS = ["-O2", "-std=c99", "-fPIC", "-shared", "-pthread", "-DLD_THREADS", "-Werror=implicit-function-declaration",
         *TUNING]
CODES = {0: "ok", 1: "failed", 2: "condition", 3: "full", 4: "singular", 5: "newton", 6: "pause", 7: "budget",
         8: "memory"}
_D = ctypes.POINTER(ctypes.c_double)
builds = loads = 0              # libraries compiled and loaded by this process (read by tests and benchmarks)


class BuildError(LoopdynError, RuntimeError):
    """The C compiler failed on generated code (a bug: please report the model)."""


def compiler() -> str | None:
    return shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")


def native(model):
    """The model's :class:`Library` bound to its parameter values, built or loaded on first call
    and shared by every :meth:`~loopdyn.NumericModel.with_params` copy; None without a compiler,
    without a C form of the model, or with ``LOOPDYN_NATIVE=0``."""
    if model._native is None:
        slot = model._shared
        with _BUILDING:                  # one build per model, whichever thread asks first
            if slot.library is None:
                _load(model, slot)
        model._native = slot.library.bind(model._p) if slot.library else False
    return model._native or None


_BUILDING = threading.Lock()


def _load(model, slot):
    """Build or load ``model``'s library into ``slot`` (False when there is none)."""
    lib = None
    try:
        if os.environ.get("LOOPDYN_NATIVE", "1") != "0" and model.c_source and compiler():
            try:
                path = build(model.c_source)
            except OSError:              # an unwritable cache folder: a build for this process only
                path = build(model.c_source, Path(tempfile.mkdtemp(prefix="loopdyn-native-")))
            lib = Library(model, path)
            global loads
            loads += 1
    finally:
        slot.library = lib or False


def build(source: str, folder: Path | None = None) -> Path:
    """Path of the shared library compiled from ``source``, compiling it unless cached.

    A source with units (:mod:`loopdyn.native.codegen`) compiles as its units, each its own
    compiler process (unit 2 on one core, units 1 and 3 after each other on the other), then one
    link; its units 2 and 3, the runtime of its dimensions and that runtime's lanes, come from
    the object cache when there (or from :func:`prepare`'s compiler if one is at work on unit 2).
    Any other source compiles as one unit."""
    cc = compiler()
    digest = _digest(cc, FLAGS, source)
    folder = Path(folder) if folder is not None else cache_dir() / "native"
    lib = folder / f"ld_{digest}.so"
    if lib.exists():
        return lib
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        src, out = Path(tmp) / "model.c", Path(tmp) / "model.so"
        src.write_text(source)
        global builds
        builds += 1
        inputs = [src]
        if source.rstrip().endswith(UNITS_END):
            inputs = _units(cc, source, src, folder)
        try:
            _link(cc, inputs, out)
        except BuildError:
            cached = [p for p in inputs if p.parent != Path(tmp)]
            if not cached:
                raise
            for p in cached:                           # a damaged runtime object: compiled again
                p.unlink(missing_ok=True)
            _link(cc, _units(cc, source, src, folder), out)
        out.replace(lib)                       # atomic: a concurrent process sees all or nothing
    return lib


def _digest(cc, flags, text) -> str:
    return hashlib.sha256("\n".join([cc, _compiler_id(cc), *flags, text]).encode()).hexdigest()[:24]


@functools.lru_cache(maxsize=None)
def _compiler_id(cc) -> str:
    """The compiler's program as a file (path, size, time): an upgraded compiler builds anew."""
    st = os.stat(os.path.realpath(cc))
    return f"{os.path.realpath(cc)} {st.st_size} {st.st_mtime_ns}"


COMPILE = [f for f in FLAGS if f != "-shared"]       # an object of a library


def _units(cc, source, src, folder) -> list:
    """The objects of the source with units at ``src``, in link order: unit 1 compiled beside it;
    units 2 and 3 from the object cache of ``folder`` (the runtime text of the dimensions,
    :func:`~loopdyn.native.codegen.runtime_of`), else, or where that fails to build, from ``src``.
    Unit 2 is the longest (2RSS+PPaP: 1.1 s, against 0.46 s for unit 1 and 0.50 s for unit 3, the
    lanes): unit 3 starts once unit 1 is done, so that those two share one core while unit 2 has
    the other (three compilers at once took 1.37-1.75 s, these 1.26-1.41 s, one unit 2 holding
    the lanes beside unit 1 1.45-1.60 s).  A source without lanes has no unit 3."""
    runtime = runtime_of(source)
    own = lambda k: _Unit(cc, src, k, src.with_name(f"unit{k}.o"))     # noqa: E731
    started = []

    def start(k):
        started.append((_runtime(cc, runtime, folder, k) if runtime is not None else None) or own(k))
        return started[-1]

    def done(k, unit):
        obj = unit if isinstance(unit, Path) else unit.wait()
        if obj is None and unit.target.parent != src.parent:        # the runtime's own build failed: the model's
            started.append(unit := own(k))
            obj = unit.wait()
        if obj is None:
            _check(cc, 1, unit.stderr)
        return obj

    try:
        second, first = start(2), own(1)
        started.append(first)
        objects = [done(1, first)]
        if has_lanes(source):
            objects.append(done(3, start(3)))
        objects.insert(1, done(2, second))
    finally:
        for u in started:
            if isinstance(u, _Unit):
                u.cancel()                                 # only where an error came first
    return objects


def _link(cc, inputs, out):
    run = subprocess.run([cc, *accepted(cc, FLAGS), "-o", str(out), *map(str, inputs), "-lm"], capture_output=True,
                         text=True)
    _check(cc, run.returncode, run.stderr)


def accepted(cc, flags) -> list:
    """``flags`` less :data:`TUNING` where the compiler ``cc`` rejects those (asked once per compiler)."""
    return flags if _takes_tuning(cc) else [f for f in flags if f not in TUNING]


@functools.lru_cache(maxsize=None)
def _takes_tuning(cc) -> bool:
    run = subprocess.run([cc, *TUNING, "-x", "c", "-c", "-o", os.devnull, "-"], input="int x;\n",
                         capture_output=True, text=True)
    return run.returncode == 0


def _check(cc, code, stderr):
    if code:
        raise BuildError(f"{cc} failed on the generated source:\n{stderr[-2000:]}")


class _Unit:
    """One compiler process making the object ``target`` of unit ``unit`` of the source ``src``,
    into a file of its own renamed onto ``target`` once whole (concurrent processes never see
    half an object); with ``text``, ``src`` is written first, in a folder of its own."""

    def __init__(self, cc, src, unit, target, text=None):
        self.target, self.stderr, self.folder = target, "", None
        if text is not None:
            self.folder = Path(tempfile.mkdtemp(prefix=".unit-", dir=target.parent))
            src = self.folder / "model.c"              # the same name as a model's own unit 2
            src.write_text(text)
        self.obj = (self.folder or target.parent) / f".{target.name}.{os.getpid()}.tmp"
        self.lock, self.pid = threading.Lock(), os.getpid()
        self.job = subprocess.Popen([cc, *accepted(cc, COMPILE), f"-DLD_UNIT={unit}", "-c", "-o", str(self.obj), str(src)],
                                    stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)

    def wait(self) -> Path | None:
        """The object, or None if the compiler failed (its message in ``stderr``)."""
        with self.lock:
            if self.job is not None:
                self.stderr = self.job.communicate()[1]
                if not self.job.returncode:
                    with contextlib.suppress(FileNotFoundError):    # its folder removed meanwhile (a cache gone)
                        os.replace(self.obj, self.target)
                self.job = None
                self._clean()
        return self.target if self.target.exists() else None

    def cancel(self):
        """Stop the compiler if still at work (an object it finished still goes to ``target``)."""
        with self.lock:
            if self.job is not None and self.job.poll() is None:
                self.job.kill()
        self.wait()

    def _clean(self):
        Path(self.obj).unlink(missing_ok=True)
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)


# The cached objects' names by unit
_OBJECTS = {2: "runtime", 3: "lanes"}
# The compilers at work on a runtime object (its cache path -> _Unit), started by prepare
_PENDING: dict = {}
_PENDING_LOCK = threading.Lock()


def _runtime(cc, text, folder, number=2):
    """The cached object of unit ``number`` (2, the runtime, or 3, its lanes) of the runtime text
    ``text`` under ``folder`` (a Path), the compiler at work on it (a _Unit), or a new compiler
    started on it; None where the folder is not writable."""
    target = folder / f"{_OBJECTS[number]}_{_digest(cc, COMPILE, text)}.o"
    with _PENDING_LOCK:
        if target.exists():
            return target
        unit = _PENDING.pop(target, None)
        if unit is None:
            try:
                unit = _Unit(cc, None, number, target, text)
            except OSError:
                return None
        return unit


def prepare(n, m, m_h, k, nnz_J=None) -> "_Unit | None":
    """Start compiling the runtime unit of a model of dimensions ``(n, m, m_h, k)`` in the
    background, unless its object is cached, so that :func:`build` finds it done or under way
    (the derivation and the code generation meanwhile run on another core).  Returns the compiler
    at work (for :meth:`_Unit.cancel`), or None (nothing to do, no compiler, ``LOOPDYN_NATIVE=0``,
    or a model that may take the sparse path: ``nnz_J`` nonzeros of J, None if not known; J
    decides alone, M's pattern is not known yet, so a model with sparse J and dense M keeps the
    dense path without this head start)."""
    cc = compiler()
    may_be_sparse = n >= SPARSE_MIN_N if nnz_J is None else sparse_shape(n, m, nnz_J)
    if os.environ.get("LOOPDYN_NATIVE", "1") == "0" or not cc or may_be_sparse or not _core_free():
        return None            # (the sparse path's unit holds its patterns, not known yet)
    folder = cache_dir() / "native"
    try:                       # a head start only: whatever stops it leaves the build to build()
        folder.mkdir(parents=True, exist_ok=True)
        unit = _runtime(cc, runtime_unit(n, m, m_h, k), folder)
    except (OSError, subprocess.SubprocessError):
        return None
    if not isinstance(unit, _Unit):
        return None
    with _PENDING_LOCK:
        _PENDING[unit.target] = unit
    return unit


def _core_free() -> bool:
    """Whether a core is free for the early compile beside the derivation's: the load average of
    the last minute below the process's cores less a half.  On a busy machine the compiler would
    take the derivation's core (2RSS+PPaP at load 2.3 on 2 cores: 2.0 s cold, as without it), and
    :func:`build` compiles both units at once after the code generation instead."""
    try:
        return os.getloadavg()[0] < cores() - 0.5
    except (AttributeError, OSError):             # no load average (Windows): assume a free core
        return True


@contextlib.contextmanager
def prepared():
    """A callable ``(n, m, m_h, k, nnz_J)`` starting :func:`prepare` (for ``derive(dimensions=...)``); an
    error in the block stops the compilers it started."""
    started = []
    try:
        yield lambda *dims: started.append(prepare(*dims))
    except BaseException:
        for unit in filter(None, started):
            with _PENDING_LOCK:
                _PENDING.pop(unit.target, None)
            unit.cancel()
        raise


@atexit.register
def _cancel_pending():
    """No compiler outlives the process that started it."""
    with _PENDING_LOCK:
        units = list(_PENDING.values())
        _PENDING.clear()
    for unit in units:
        if unit.pid == os.getpid():            # not a forked child's copy of its parent's list
            unit.cancel()


# The one-evaluation entry from Python (call.c): one extension module for every model, built for
# the running Python and NumPy and cached beside the libraries; None where it cannot be (no
# Python headers, no compiler, LOOPDYN_NATIVE=0), and the ctypes path serves instead.
_EXTENSION = []


def extension():
    """The ``_ldcall`` module of :mod:`loopdyn.native`'s ``call.c``, built or loaded on first call,
    or None."""
    if not _EXTENSION:
        with _BUILDING:
            if not _EXTENSION:
                _EXTENSION.append(_load_extension())
    return _EXTENSION[0]


def _load_extension():
    import importlib.util
    import sysconfig
    include = Path(sysconfig.get_paths()["include"])
    cc = compiler()
    if os.environ.get("LOOPDYN_NATIVE", "1") == "0" or not cc or not (include / "Python.h").exists():
        return None
    flags = ["-O2", "-fPIC", "-shared", f"-I{include}", f"-I{np.get_include()}"]
    suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
    text = resources.files(__package__).joinpath("call.c").read_text()
    name = f"ldcall_{_digest(cc, [*flags, sys.version, np.__version__], text)}{suffix}"
    try:
        path = _built(cc, flags, text, name, cache_dir() / "native")
    except OSError:
        path = _built(cc, flags, text, name, Path(tempfile.mkdtemp(prefix="loopdyn-native-")))
    if path is None:
        return None
    spec = importlib.util.spec_from_file_location("_ldcall", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _built(cc, flags, text, name, folder):
    """``folder / name`` compiled from the C ``text`` unless there, or None if the compiler fails."""
    out = folder / name
    if not out.exists():
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=folder) as tmp:
            src = Path(tmp) / "call.c"
            src.write_text(text)
            global builds
            builds += 1
            if subprocess.run([cc, *flags, "-o", str(Path(tmp) / name), str(src)], capture_output=True).returncode:
                return None
            (Path(tmp) / name).replace(out)
    return out


def _sz(x: int) -> int:
    return max(x, 1)


def ptr(a: np.ndarray):
    """The address of a C-contiguous array (checked) for a ``c_void_p`` argument."""
    if not a.flags.c_contiguous:
        raise ValueError("an array handed to C must be C-contiguous")
    return a.ctypes.data


class Library:
    """The compiled functions of one model, with the ctypes structures of its runtime."""

    def __init__(self, model, path: Path):
        self.path = path
        self.lib = lib = ctypes.CDLL(str(path))
        n, m, mh, k = model.n, model.m, model.m_h, model.k
        self.n, self.m, self.m_h, self.k, self.p, self.nq = n, m, mh, k, n - m, n - mh
        vp, dbl, i32 = ctypes.c_void_p, ctypes.c_double, ctypes.c_int
        lib.ld_forward_dynamics.argtypes = [vp, i32, i32, vp, vp, vp, vp, vp, vp, vp, vp, vp]
        lib.ld_inverse_dynamics.argtypes = [vp, i32, i32, vp, vp, vp, vp, vp, vp, dbl, dbl, vp, vp, vp, vp, vp]
        lib.ld_inverse_kinematics.argtypes = [vp, i32, i32, vp, vp, vp, vp, vp, vp, dbl, dbl, vp, vp, vp, vp, vp, vp, vp]
        lib.ld_simulate.argtypes = [vp, vp, vp]
        lib.ld_residual.argtypes, lib.ld_residual.restype = [vp, i32, vp, vp], dbl
        for f in (lib.ld_forward_dynamics, lib.ld_inverse_dynamics, lib.ld_inverse_kinematics, lib.ld_simulate):
            f.restype = i32
        self.Rhs = type("Rhs", (ctypes.Structure,), {"_fields_": [
            ("ind_q", ctypes.c_int * _sz(self.nq)), ("dep_q", ctypes.c_int * _sz(mh)),
            ("ind_u", ctypes.c_int * _sz(self.p)), ("dep_u", ctypes.c_int * _sz(m)),
            ("tau", dbl * _sz(k)), ("tol", dbl), ("t_ref", dbl), ("q_ref", dbl * n), ("qd_ref", dbl * n), ("qdd_ref", dbl * n),
            ("qddd_ref", dbl * n), ("slope_ref", dbl * _sz(mh * (self.nq + 1))),
            ("q", dbl * n), ("u", dbl * n), ("qd", dbl * n), ("growth", dbl), ("shrink0", dbl), ("near", i32), ("rated", i32), ("sloped", i32),
            ("nfev", ctypes.c_long), ("nfev_x", ctypes.c_long),
            ("law", i32), ("pp_n", i32), ("pp_order", i32), ("pp_x", _D), ("pp_c", _D),
            ("act", ctypes.c_int * _sz(k)), ("act_dep", ctypes.c_int * _sz(m)), ("kp", dbl * _sz(k)),
            ("kd", dbl * _sz(k))]})
        ny = self.nq + self.p
        self.Sim = type("Sim", (ctypes.Structure,), {"_fields_": [
            ("t", dbl), ("t_end", dbl), ("h_abs", dbl), ("rtol", dbl), ("atol", dbl), ("max_step", dbl),
            ("limit", dbl), ("min_step", dbl), ("max_nfev", ctypes.c_long), ("pause", ctypes.c_long),
            ("pause_cpu", dbl), ("y", dbl * _sz(ny)), ("f", dbl * _sz(ny)), ("have_f", i32),
            ("t_eval", _D), ("n_eval", i32), ("i_eval", i32), ("t_out", _D), ("q_out", _D), ("u_out", _D),
            ("cap", i32), ("n_out", i32), ("growth", dbl)]})
        sizes = (ctypes.c_int * 6)()
        lib.ld_sizes(sizes)
        if tuple(sizes[:4]) != (n, m, mh, k) or (sizes[4], sizes[5]) != (ctypes.sizeof(self.Rhs), ctypes.sizeof(self.Sim)):
            raise BuildError(f"{path}: the library does not match the model (sizes {tuple(sizes)})")

        self.params = np.zeros(1)

    def bind(self, p) -> "Library":
        """This library evaluating with the parameters ``p`` (npar,): a view sharing the loaded code."""
        view = copy.copy(self)
        view.params = np.ascontiguousarray(np.append(np.asarray(p, dtype=float), 0.0))   # never empty
        return view

    @staticmethod
    def indices(idx) -> np.ndarray:
        return np.ascontiguousarray(idx, dtype=np.int32).reshape(-1) if len(idx) else np.zeros(1, np.int32)

    # --- the boundary: every array C reads or writes is checked here, so a wrong shape or index is
    # --- a ValueError naming the argument and never a read past a buffer
    @staticmethod
    def _samples(t) -> tuple:
        t = np.ascontiguousarray(t, dtype=float)
        if t.ndim != 1 or not len(t):
            raise ValueError(f"t must be a non-empty 1-d array of times, got shape {t.shape}")
        return t, len(t)

    @staticmethod
    def _rows(name, a, shape) -> np.ndarray:
        """``a`` as a C-contiguous float64 array of ``shape`` (one sample (n,) stands for (1, n))."""
        a = np.asarray(a, dtype=float)
        if a.ndim == len(shape) - 1 and shape[0] == 1:
            a = a[None]
        if a.shape != shape:
            raise ValueError(f"{name} has shape {a.shape}, expected {shape}")
        return np.ascontiguousarray(a)

    def _index_list(self, name, idx, count) -> list:
        """``idx`` as a list of ``count`` indices of coordinates (0 <= i < n); Python lists, as the
        arrays are short and this runs at every call."""
        a = np.asarray(idx)
        if a.size and a.dtype.kind not in "iu":
            raise ValueError(f"{name} must hold integer indices, got {a.dtype}")
        out = a.reshape(-1).tolist()
        if len(out) != count:
            raise ValueError(f"{name} has {len(out)} indices, expected {count}")
        if out and (min(out) < 0 or max(out) >= self.n):
            raise ValueError(f"{name} must be indices in 0..{self.n - 1}, got {out}")
        return out

    def check_indices(self, name, idx, count) -> np.ndarray:
        """``idx`` as ``count`` distinct int32 indices of coordinates (0 <= i < n)."""
        out = self._index_list(name, idx, count)
        if len(set(out)) != len(out):
            raise ValueError(f"{name} must be distinct indices, got {out}")
        return self.indices(out)

    def _split(self, ind, dep, what="speeds") -> tuple:
        """The independent (p) and dependent (m) index arrays of a partition: together each
        coordinate once."""
        ind = self._index_list(f"independent {what}", ind, self.p)
        dep = self._index_list(f"dependent {what}", dep, self.m)
        if sorted(ind + dep) != list(range(self.n)):
            raise ValueError(f"the independent and dependent {what} must name each of the {self.n} coordinates "
                             f"once, got {ind} and {dep}")
        return self.indices(ind), self.indices(dep)

    def _inputs(self, tau, N) -> np.ndarray:
        """``τ`` as (N, k): one (k,) for every sample, or one row per sample."""
        a = np.asarray(tau, dtype=float)
        if self.k == 0:
            return np.zeros((N, 1))
        if a.shape not in ((self.k,), (1, self.k), (N, self.k)):
            raise ValueError(f"tau has shape {a.shape}, expected ({self.k},) or ({N}, {self.k})")
        return np.ascontiguousarray(np.broadcast_to(a, (N, self.k)))

    def forward_dynamics(self, t, q, u, tau, ind_u, dep_u, threads=None):
        """``(code, q̇, u̇ (N, n), first bad sample)`` at N consistent states under ``τ`` (N, k): eq. (20).
        ``threads``: see :func:`~loopdyn.native.threads.thread_count` (here and below)."""
        t, N = self._samples(t)
        q, u = (self._rows(name, x, (N, self.n)) for name, x in (("q", q), ("u", u)))
        tau = self._inputs(tau, N)
        qd, ud, bad = np.empty((N, self.n)), np.empty((N, self.n)), np.zeros(1, np.int32)
        ind, dep = self._split(ind_u, dep_u)        # named: a temporary would be freed
        code = self.lib.ld_forward_dynamics(ptr(self.params), N, thread_count(N, threads), ptr(t), ptr(q), ptr(u), ptr(tau), ptr(ind), ptr(dep),
                                            ptr(qd), ptr(ud), ptr(bad))
        return CODES[code], qd, ud, int(bad[0])

    def residual(self, t, q) -> float:
        """``max |f(q, t)|`` over N samples ``t`` (N,), ``q`` (N, n) (NaN where one is NaN): the
        position constraints' largest residual, from their values alone."""
        t, N = self._samples(t)
        q = self._rows("q", q, (N, self.n))
        return float(self.lib.ld_residual(ptr(self.params), N, ptr(t), ptr(q)))

    def single(self, ind_u, dep_u, cond_limit=1e6, growth_limit=None) -> "Single":
        """The entry for one evaluation at a time from Python under the partition ``ind_u``,
        ``dep_u`` (p and m indices of speeds): an object whose ``forward_dynamics(t, q, u, τ)``
        gives ``(q̇, u̇)`` (n,) (eq. 20) and ``inverse_dynamics(t, q, u, u̇)`` gives ``τ`` (k,) (eq.
        19; BᵀQ's condition limit ``cond_limit``, the partition's ``growth_limit``, default the
        same), each bit for bit the batched call's for one sample and raising
        :class:`~loopdyn.SingularConfigurationError` where that fails.  A C extension module
        (``call.c``, 0.2-0.4 µs over the evaluation on the 2RSS+PPaP) where Python's headers are
        installed, else the same calls through ctypes (:class:`Single`)."""
        ind, dep = self._split(ind_u, dep_u)
        growth_limit = float(cond_limit if growth_limit is None else growth_limit)
        ext = extension()
        if ext is None:
            return Single(self, ind, dep, growth_limit, float(cond_limit))
        fn = lambda name: ctypes.cast(getattr(self.lib, name), ctypes.c_void_p).value   # noqa: E731
        self.lib.ld_work_size.restype, self.lib.ld_work_size.argtypes = ctypes.c_size_t, [ctypes.c_int]
        return ext.Single(self, fn("ld_forward_dynamics_1"), fn("ld_inverse_dynamics_1") if self.k == self.p else 0,
                          self.params, self.n, self.k, ind[:self.p].tolist(), dep[:self.m].tolist(), growth_limit,
                          float(cond_limit), self.lib.ld_work_size(0), self.lib.ld_work_size(1), _failed)

    def inverse_dynamics(self, t, q, u, ud, ind_u, dep_u, cond_limit, growth_limit=None, threads=None):
        """``(code, τ (N, k), cond (N,), first bad sample, growth (N,), sign (N,))`` over N samples
        (eq. 19): cond the 1-norm condition of BᵀQ (limit ``cond_limit``), growth the partition's
        (limit ``growth_limit``, default the same), sign that of det Ĵ · det BᵀQ."""
        if self.k != self.p:
            raise ValueError(f"inverse dynamics in C needs as many inputs as degrees of freedom ({self.k} != {self.p})")
        t, N = self._samples(t)
        q, u, ud = (self._rows(name, x, (N, self.n)) for name, x in (("q", q), ("u", u), ("ud", ud)))
        tau, cond, bad = np.zeros((N, _sz(self.k))), np.full(N, np.nan), np.zeros(1, np.int32)
        ind, dep = self._split(ind_u, dep_u)
        growth, sign = np.full(N, np.inf), np.zeros(N)
        code = self.lib.ld_inverse_dynamics(ptr(self.params), N, thread_count(N, threads), ptr(t), ptr(q), ptr(u), ptr(ud), ptr(ind), ptr(dep),
                                            float(cond_limit if growth_limit is None else growth_limit),
                                            float(cond_limit), ptr(tau), ptr(cond), ptr(growth), ptr(sign), ptr(bad))
        return CODES[code], tau[:, :self.k], cond, int(bad[0]), growth, sign

    def inverse_kinematics(self, t, qi, ui, udi, ind, dep, q0, tol=1e-12, cond_limit=1e10, threads=None):
        """``(code, q, u, u̇ (N, n), |f| (N,), first bad sample, growth (N,), sign of det Ĵ (N,))`` by
        continuation from ``q0``
        (holonomic models: the independent coordinates are the independent speeds)."""
        if self.m_h != self.m:
            raise ValueError("inverse kinematics in C needs holonomic constraints only")
        t, N = self._samples(t)
        qi, ui, udi = (self._rows(name, x, (N, self.p)) for name, x in (("qi", qi), ("ui", ui), ("udi", udi)))
        q, u, ud = np.zeros((N, self.n)), np.zeros((N, self.n)), np.zeros((N, self.n))
        q[0] = self._rows("q0", q0, (1, self.n))[0]
        res, bad = np.zeros(N), np.zeros(1, np.int32)
        ind, dep = self._split(ind, dep, "coordinates")
        growth, sign = np.full(N, np.inf), np.zeros(N)
        code = self.lib.ld_inverse_kinematics(ptr(self.params), N, thread_count(N, threads), ptr(t), ptr(qi), ptr(ui), ptr(udi), ptr(ind), ptr(dep),
                                              float(tol), float(cond_limit), ptr(q), ptr(u), ptr(ud), ptr(res),
                                              ptr(growth), ptr(sign), ptr(bad))
        return CODES[code], q, u, ud, res, int(bad[0]), growth, sign

    LAWS = {"constant": 0, "table": 1, "pd": 2, "computed_torque": 3}    # runtime.h: LD_LAW_*

    def context(self, t, q, ind_q, ind_u, tau, tol, law=None):
        """The C right-hand side of one partition for :meth:`simulate` (an ``Rhs``): independent
        coordinates ``ind_q`` (n - m_h) and speeds ``ind_u`` (p), inputs ``tau`` (k,), Newton's
        tolerance and reference ``(t, q)``, q (n,).  ``law``: None (the constant ``tau``) or the
        input law's compiled form (:meth:`set_law`)."""
        ctx = self.Rhs(tol=float(tol), t_ref=float(t))
        if law is not None:
            self.set_law(ctx, **law)
        for what, idx, count, ind, dep in (("coordinates", ind_q, self.nq, "ind_q", "dep_q"),
                                           ("speeds", ind_u, self.p, "ind_u", "dep_u")):
            idx = self.check_indices(f"independent {what}", idx, count)[:count].tolist()
            getattr(ctx, ind)[:count] = idx
            chosen = set(idx)
            getattr(ctx, dep)[:self.n - count] = [i for i in range(self.n) if i not in chosen]
        ctx.tau[:self.k] = self._inputs(tau, 1)[0, :self.k].tolist()
        ctx.q_ref[:] = self._rows("q", q, (1, self.n))[0].tolist()
        return ctx

    def simulate(self, rhs, sim) -> str:
        return CODES[self.lib.ld_simulate(ptr(self.params), ctypes.byref(rhs), ctypes.byref(sim))]

    def set_law(self, ctx, kind, x, c, act=(), kp=(), kd=()):
        """Give ``ctx`` the input law ``kind`` (a key of :data:`LAWS`): the piecewise polynomial of
        breakpoints ``x`` (N + 1,) and coefficients ``c`` (order + 1, N, k), highest power first
        (SciPy's ``PPoly``), as the table or the reference of the coordinates ``act`` (k indices),
        with the gains ``kp``, ``kd`` (k,).  The arrays stay referenced by ``ctx``."""
        x = np.ascontiguousarray(x, dtype=float)
        c = np.asarray(c, dtype=float)
        if kind not in self.LAWS or x.ndim != 1 or len(x) < 2 or c.shape[1:] != (len(x) - 1, self.k):
            raise ValueError(f"input law {kind!r}: breakpoints {x.shape} and coefficients {c.shape} do not make a "
                             f"piecewise polynomial of {self.k} inputs")
        coef = np.ascontiguousarray(np.transpose(c, (1, 0, 2)))       # (N, order + 1, k): C's layout
        ctx.law, ctx.pp_n, ctx.pp_order = self.LAWS[kind], len(x) - 1, len(c) - 1
        ctx.pp_x, ctx.pp_c = x.ctypes.data_as(_D), coef.ctypes.data_as(_D)
        ctx.keep = (x, coef)                                          # the memory C reads
        if kind in ("pd", "computed_torque"):
            act = self.check_indices("controlled coordinates", act, self.k)[:self.k]
            ctx.act[:self.k] = act.tolist()
            if kind == "computed_torque":
                if self.k != self.p:
                    raise ValueError(f"computed torque needs as many inputs as degrees of freedom ({self.k} != {self.p})")
                ctx.act_dep[:self.m] = np.setdiff1d(np.arange(self.n), act).tolist()
            for name, g in (("kp", kp), ("kd", kd)):
                getattr(ctx, name)[:self.k] = self._rows(name, g, (1, self.k))[0].tolist()


def _failed(entry, code, t, q, cond):
    """Raise the error of a failed evaluation of :meth:`Library.single` (runtime codes, :data:`CODES`)."""
    what = {"forward_dynamics": "the partition's Ĵ or the reduced mass matrix BᵀMB (eq. 20)",
            "inverse_dynamics": "the partition's Ĵ" if CODES[code] == "singular" else "BᵀQ or the partition's Ĵ (eq. 19)"}
    raise SingularConfigurationError(what[entry], float("inf") if CODES[code] == "singular" else cond, q=q, t=t)


class Single:
    """:meth:`Library.single` through ctypes: the batched calls for one sample (where the extension
    module cannot be built)."""

    def __init__(self, lib, ind, dep, growth_limit, cond_limit):
        self.lib, self.ind, self.dep, self.limits = lib, ind, dep, (growth_limit, cond_limit)

    def forward_dynamics(self, t, q, u, tau):
        code, qd, ud, _ = self.lib.forward_dynamics([t], q, u, tau, self.ind, self.dep, threads=1)
        if code != "ok":
            _failed("forward_dynamics", _NUMBERS[code], t, q, 0.0)
        return qd[0], ud[0]

    def inverse_dynamics(self, t, q, u, ud):
        code, tau, cond = self.lib.inverse_dynamics([t], q, u, ud, self.ind, self.dep, self.limits[1], self.limits[0],
                                                    threads=1)[:3]
        if code != "ok":
            _failed("inverse_dynamics", _NUMBERS[code], t, q, cond[0])
        return tau[0]


_NUMBERS = {v: k for k, v in CODES.items()}
