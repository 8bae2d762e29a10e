"""The counted-flop limit of a compiled model: what one inverse-dynamics sample and one state of
the right-hand side cost at this machine's peak, beside what they take.

    python benchmarks/flops.py [rss_ppap five_bar ...]     # one table; asserts nothing about time

The count, per sample:
- **generated code**: every binary ``+ - * /`` of the group's C (``ld_dynamics``: M, h, Q, J, J̇u+ẇ,
  V, wk) after CSE, and its transcendental calls, a sine and a cosine of one argument counted as
  one ``sincos`` (glibc computes both at once);
- **linear algebra** of the dense chain (``native/chain.c``), at its minimum flops: the LU of Ĵ
  (m×m, 2m³/3) and its solves for the p columns of X = Ĵ⁻¹J_I (2m²p); then for inverse dynamics
  (eq. 19) M u̇ + h (2n²), Bᵀ of it and of Q (2mp(k+1)), the p×p LU of BᵀQ with its solve, and the
  explicit inverse its 1-norm condition number takes (2p³); for the right-hand side (eq. 20) Qτ
  (2nk), BᵀM and Bᵀf (2mp(n+1)), the stacked n×n LU (2n³/3) and solve (2n²), and q̇ = V u + wk (2n²).

The machine's rates are measured here by a small C kernel built with ``-O2 -march=native`` (FMA
where the processor has it): eight independent fused multiply-add chains (2 flops each), and
``sincos`` of arguments spread over [-3, 3] rad (joint angles: no long argument reduction).  The
limit is flops / peak + sincos calls × their time: no code does better, so ``time / limit`` is
how far from the machine the evaluation is.
"""
from __future__ import annotations

import functools
import re
import subprocess
import sys
import tempfile
from pathlib import Path

_RATES_C = r"""
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <time.h>
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
int main(void)
{
    volatile double seed = 1.0000001;
    double a[8], x = seed, y = 1e-9, best_f = 0.0, best_s = 1e9;
    for (int round = 0; round < 5; round++) {
        for (int i = 0; i < 8; i++) a[i] = seed * (i + 1);
        const long reps = 20000000;
        double t0 = now();
        for (long r = 0; r < reps; r++)
            for (int i = 0; i < 8; i++) a[i] = fma(a[i], x, y);
        double t1 = now(), s = 0.0;
        for (int i = 0; i < 8; i++) s += a[i];
        const double rate = 2.0 * 8 * reps / (t1 - t0);
        best_f = rate > best_f ? rate : best_f;
        const int calls = 2000000;
        double acc = 0.0, v = seed;
        t0 = now();
        for (int i = 0; i < calls; i++) { double sn, cs; sincos(v, &sn, &cs); acc += sn + cs; v += 0.37; if (v > 3.0) v -= 6.0; }
        t1 = now();
        const double ns = (t1 - t0) / calls * 1e9;
        best_s = ns < best_s ? ns : best_s;
        if (s + acc == 0.123) puts("");
    }
    printf("%.6g %.6g\n", best_f, best_s);
    return 0;
}
"""


@functools.lru_cache(maxsize=1)
def machine_rates() -> tuple:
    """``(flops per second, seconds per sincos)`` of one core: the best of five rounds."""
    from loopdyn.native.library import compiler
    cc = compiler()
    with tempfile.TemporaryDirectory() as tmp:
        src, exe = Path(tmp) / "rates.c", Path(tmp) / "rates"
        src.write_text(_RATES_C)
        subprocess.run([cc, "-O2", "-march=native", "-o", str(exe), str(src), "-lm"], check=True,
                       capture_output=True)
        out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split()
    return float(out[0]), float(out[1]) * 1e-9


def group_body(model, group: str = "dynamics") -> str:
    """The C statements of one generated group (its double copy)."""
    src = model.c_source
    start = src.index(f"void R(ld_{group})(")
    return src[start:src.index("\n}\n", start)]


_BINARY = re.compile(r"(?<=[\w)\]])\s*([-+*/])\s*(?=[\w(.])")
_NUMBER = re.compile(r"(?<![\w.])(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")     # 1e-3: no operator in it
_CALL = re.compile(r"\b(sin|cos|tan|exp|log|pow|sqrt|atan2|asin|acos|atan|sinh|cosh|tanh)\(")


def expression_flops(expr: str, pairs: dict) -> tuple:
    """``(flops, other calls)`` of one printed C expression: its binary operators (a unary minus is
    a sign, not counted) and ``sqrt`` as one flop each, the other library calls apart; the
    arguments of sin and cos go into ``pairs`` ({'sin': set, 'cos': set}), to count one sincos
    for each distinct argument of either."""
    expr = _NUMBER.sub("1", expr)
    flops, calls = len(_BINARY.findall(expr)), 0
    for m in _CALL.finditer(expr):
        name, depth, i = m.group(1), 1, m.end()
        while depth:                           # the call's argument
            depth += {"(": 1, ")": -1}.get(expr[i], 0)
            i += 1
        if name in pairs:
            pairs[name].add(expr[m.end():i - 1].strip())
        elif name == "sqrt":
            flops += 1
        else:
            calls += 1
    return flops, calls


def generated_flops(model, group: str = "dynamics") -> tuple:
    """``(flops, transcendental calls)`` of a group's statements (sin and cos of one argument one
    call; those the group reads from ld_trig's table count as the calls that fill it)."""
    from loopdyn.native.codegen import TABLE_READ
    flops, calls, pairs = 0, 0, {"sin": set(), "cos": set()}
    for line in group_body(model, group).splitlines():
        line = line.strip()
        line = TABLE_READ.sub(lambda m: f"{'cos' if m.group(1) else 'sin'}(_q{m.group(2)})", line)
        if "=" not in line or line.startswith(("memset", "(void)")) or re.match(r"const real _[qup]\d+ =", line):
            continue
        f, c = expression_flops(line.split("=", 1)[1], pairs)
        flops, calls = flops + f, calls + c
    return flops, calls + len(pairs["sin"] | pairs["cos"])


def algebra_flops(model) -> dict:
    """Minimum flops of the dense chain's linear algebra per sample: ``{'id': …, 'rhs': …}``."""
    n, m, k = model.n, model.m, model.k
    p = n - m
    elim = 2 * m**3 / 3 + 2 * m * m * p
    inverse = 2 * n * n + 2 * m * p * (k + 1) + 2 * p**3 / 3 + 2 * p * p + 2 * p**3
    forward = 2 * n * k + 2 * m * p * (n + 1) + 2 * n**3 / 3 + 2 * n * n + 2 * n * n
    return {"id": elim + inverse, "rhs": elim + forward}


def limits(model) -> dict:
    """The counted-flop limit [µs] of one inverse-dynamics sample and one right-hand side state, and
    the counts it is made of."""
    rate, sincos = machine_rates()
    gen, calls = generated_flops(model)
    alg = algebra_flops(model)
    out = {"generated_flops": gen, "sincos": calls, "peak_gflops": rate / 1e9, "sincos_ns": sincos * 1e9}
    for key in ("id", "rhs"):
        out[f"{key}_flops"] = gen + alg[key]
        out[f"{key}_limit_us"] = ((gen + alg[key]) / rate + calls * sincos) * 1e6
    return out


def table(rows) -> str:
    """``rows``: (name, limits(), ID µs, RHS µs) -> the printed table."""
    lines = [f"{'mechanism':12s} {'gen flops':>9s} {'sincos':>6s} {'ID flops':>8s} {'limit µs':>8s} {'ID µs':>7s} "
             f"{'ratio':>6s} {'RHS flops':>9s} {'limit µs':>8s} {'RHS µs':>7s} {'ratio':>6s}", "-" * 96]
    for name, lim, id_us, rhs_us in rows:
        lines.append(f"{name:12s} {lim['generated_flops']:9d} {lim['sincos']:6d} {lim['id_flops']:8.0f} "
                     f"{lim['id_limit_us']:8.3f} {id_us:7.3f} {id_us / lim['id_limit_us']:6.1f} {lim['rhs_flops']:9.0f} "
                     f"{lim['rhs_limit_us']:8.3f} {rhs_us:7.3f} {rhs_us / lim['rhs_limit_us']:6.1f}")
    if rows:
        lim = rows[0][1]
        lines.append(f"(one core: {lim['peak_gflops']:.1f} GFLOP/s with FMA, {lim['sincos_ns']:.1f} ns per sincos; "
                     "ratio = time / limit)")
    return "\n".join(lines)


def main(argv=None):
    import numpy as np

    import loopdyn as ld
    from loopdyn.cache import cached_model
    from loopdyn.native.library import native
    from loopdyn.native.threads import one_thread
    sys.path[:0] = [str(Path(__file__).resolve().parent)]
    import run
    names = (argv if argv is not None else sys.argv[1:]) or ["five_bar", "rss_ppap"]
    rows = []
    with one_thread():
        for name in names:
            mech = getattr(ld.examples, name)()
            model, _ = cached_model(mech)
            lib = native(model)
            q, u, ind = run.state(model)
            dep = run.complement(model.n, ind)
            N = 10_000
            Q, U, T = np.tile(q, (N, 1)), np.tile(u, (N, 1)), np.zeros(N)
            tau = np.zeros(model.k)
            rhs = min(run.median_time(lambda: lib.forward_dynamics(T, Q, U, tau, ind, dep), 3) for _ in range(3))
            ud = lib.forward_dynamics(T, Q, U, tau, ind, dep)[2]
            inv = min(run.median_time(lambda: lib.inverse_dynamics(T, Q, U, ud, ind, dep, 1e10), 3) for _ in range(3))
            rows.append((name, limits(model), inv / N * 1e6, rhs / N * 1e6))
    print(table(rows))


if __name__ == "__main__":
    main()
