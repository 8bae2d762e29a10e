"""Build (once, cached) and run ``closed_loop.cpp``: Pinocchio's closed-loop dynamics in C++.

    python benchmarks/pin_cpp/driver.py          # builds it (~4 min on 2 busy cores), prints the path

Optional: nothing in the tests needs it.  The build uses the headers, libraries and Eigen the
pip packages ``pin`` and ``cmeel-eigen`` install, links ``libpinocchio_default`` (its explicit
template instantiations), and caches the binary under ``$LOOPDYN_CACHE/bench`` or else
``~/.cache/loopdyn-bench``, keyed by the source, the flags and Pinocchio's version.
"""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

SOURCE = Path(__file__).resolve().parent / "closed_loop.cpp"
DEFINES = ["PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", "BOOST_MPL_LIMIT_LIST_SIZE=30", "BOOST_MPL_LIMIT_VECTOR_SIZE=30",
           "BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "BOOST_FUSION_INVOKE_MAX_ARITY=12", "NDEBUG"]
FLAGS = ["-O3", "-std=c++17", "-Wno-deprecated-declarations"]


def cache_dir() -> Path:
    root = os.environ.get("LOOPDYN_CACHE")
    return Path(root) / "bench" if root else Path.home() / ".cache" / "loopdyn-bench"


def prefix() -> Path | None:
    """The cmeel prefix holding Pinocchio's and Eigen's headers, or None."""
    try:
        import pinocchio
    except ImportError:
        return None
    p = Path(pinocchio.__file__).resolve()
    while p.name != "cmeel.prefix" and p != p.parent:
        p = p.parent
    return p if (p / "include" / "pinocchio").is_dir() and (p / "include" / "eigen3").is_dir() else None


def _command(pre: Path, out: Path) -> list[str]:
    return (["g++", *FLAGS, *(f"-D{d}" for d in DEFINES), f"-I{pre / 'include'}", f"-I{pre / 'include' / 'eigen3'}",
             str(SOURCE), "-o", str(out), f"-L{pre / 'lib'}", "-lpinocchio_default", f"-Wl,-rpath,{pre / 'lib'}"])


def binary() -> Path | None:
    """The cached binary for this source and Pinocchio, or None when it is not built."""
    pre = prefix()
    if pre is None:
        return None
    import pinocchio
    key = hashlib.sha256(SOURCE.read_bytes() + " ".join(_command(pre, Path("x"))).encode()
                         + pinocchio.__version__.encode()).hexdigest()[:16]
    path = cache_dir() / f"closed_loop-{key}"
    return path


def built() -> Path | None:
    path = binary()
    return path if path is not None and path.exists() else None


def build() -> Path:
    """Compile into the cache (atomically: a run at the same time sees the old state or the binary)."""
    path, pre = binary(), prefix()
    if path is None:
        raise RuntimeError("Pinocchio's headers or Eigen are missing: pip install pin cmeel-eigen")
    if path.exists():
        return path
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    subprocess.run(_command(pre, tmp), check=True)
    tmp.replace(path)
    return path


def run(exe: Path, description: str, q, v, a, tau) -> dict:
    """Time ID, KKT forward and constraintDynamics on the samples (rows of q, v, a, tau).

    Returns µs per sample (``id_us``, ``kkt_us``, ``cd_us``) and the outputs ``tau`` (N × k),
    ``a_kkt``, ``a_cd`` (N × nv)."""
    q, v, a, tau = (np.atleast_2d(np.asarray(x, float)) for x in (q, v, a, tau))
    N, nv, k = len(q), q.shape[1], tau.shape[1]
    with tempfile.TemporaryDirectory() as tmp:
        model, samples, out = (Path(tmp) / n for n in ("model.txt", "samples.bin", "out.bin"))
        model.write_text(description)
        np.concatenate([[N], np.hstack([q, v, a, tau]).ravel()]).tofile(samples)
        r = subprocess.run([str(exe), str(model), str(samples), str(out)], capture_output=True, text=True, timeout=600)
        if r.returncode != 0:
            raise RuntimeError(f"{exe.name} failed: {r.stderr.strip()}")
        o = np.fromfile(out).reshape(N, k + 2 * nv)
    times = dict(line.split() for line in r.stdout.splitlines())
    return {**{key: float(val) for key, val in times.items()}, "tau": o[:, :k], "a_kkt": o[:, k:k + nv],
            "a_cd": o[:, k + nv:]}


if __name__ == "__main__":
    print(build())
    sys.exit(0)
