"""What a new user waits for: the first solve (and gradient) in a fresh process.

Usage: ``python benchmarks/first_call.py [--repeats 3] [--json PATH]``.

Each case runs in a fresh Python process (imports excluded, tracing + compilation + run
included), ``--repeats`` times; the median is reported. The baseline is the same first solve
inside the caller's own ``jax.jit``, which compiles with XLA's default options: the ratio
says what the solvers' own compilation settings (``jaxbc._src.solvers.compile``) buy, measured
in the same run. "later solve" is the median of 7 solves after compilation. Float64, CPU.

Every child compiles: `JAX_COMPILATION_CACHE_DIR` is dropped from the children's environment,
so no persistent compilation cache (the test suite's, or one set by the caller) is read. The
"second process" rows are the exception: `jaxbc.enable_compilation_cache(dir)` with a fresh
directory, one process that fills it (first solve and gradient), then the timed one.

The program sizes (jaxpr equations of the first solve, nested ones included, and lines of its
StableHLO) do not depend on the machine's load: the evidence for a change in compile time
where the timings are noisy.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys

SETUP = """
import time, statistics, jax
jax.config.update("jax_enable_x64", True)
from jaxbc import couette, riser
C = dict(flow=couette.CouetteFlow(), material=couette.Material(), n_cells=200)
RF = riser.RiserFlow(radius=0.015, solids_flux=20.0, gas_flux=6.0)
R = dict(flow=RF, gas=riser.Gas(rho=1.2, mu=1.8e-5),
         material=riser.Material(e=0.9, d_p=1.5e-4, rho_p=1500.0), n_cells=100)
def couette_solve(mu=0.3):
    return couette.solve_couette(bottom=couette.Wall(mu=mu, e_w=0.9), **C)
def riser_solve(mu=0.3):
    return riser.solve_riser(wall=riser.Wall(mu=mu, e_w=0.9), **R)
"""

CASES = {
    "couette: first solve": "jax.block_until_ready(couette_solve())",
    "couette: first solve + gradient": (
        "jax.block_until_ready(couette_solve());"
        "jax.block_until_ready(jax.grad(lambda m: couette_solve(m).slip[0])(0.3))"
    ),
    "couette: first solve in the caller's jit (baseline)": (
        "jax.block_until_ready(jax.jit(couette_solve)(0.3))"
    ),
    "riser: first solve": "jax.block_until_ready(riser_solve())",
    "riser: first solve + gradient": (
        "jax.block_until_ready(riser_solve());"
        "jax.block_until_ready(jax.grad(lambda m: riser_solve(m).pressure_gradient)(0.3))"
    ),
    "riser: first solve in the caller's jit (baseline)": (
        "jax.block_until_ready(jax.jit(riser_solve)(0.3))"
    ),
}

LATER = """
def later(f):
    jax.block_until_ready(f())
    ts = []
    for _ in range(7):
        t = time.perf_counter(); jax.block_until_ready(f()); ts.append(time.perf_counter() - t)
    return statistics.median(ts)
print(later(couette_solve), later(riser_solve))
"""


CACHED = {
    "couette: second process, first solve": "jax.block_until_ready(couette_solve())",
    "couette: second process, first solve + gradient": CASES["couette: first solve + gradient"],
    "riser: second process, first solve": "jax.block_until_ready(riser_solve())",
    "riser: second process, first solve + gradient": CASES["riser: first solve + gradient"],
}

SIZES = """
import jaxbc
def eqns(j):
    n = 0
    for e in j.eqns:
        n += 1
        for p in e.params.values():
            for q in (p if isinstance(p, (list, tuple)) else [p]):
                inner = getattr(q, "jaxpr", None)
                if inner is not None:
                    n += eqns(getattr(inner, "jaxpr", inner))
    return n
for name, f in (("couette", lambda m: couette_solve(m).slip),
                ("riser", lambda m: riser_solve(m).pressure_gradient)):
    j = jax.make_jaxpr(f)(0.3)
    hlo = jax.jit(f).lower(0.3).as_text()
    print(name, eqns(j.jaxpr), len(hlo.splitlines()))
"""


def cached_run(code: str, cache: str) -> float:
    """Seconds of `code` in a fresh process reading the persistent cache `cache` (filled by an
    earlier process running the same code)."""
    pre = f"import jaxbc\njaxbc.enable_compilation_cache({cache!r})\n"
    script = SETUP + pre + f"t0 = time.perf_counter()\n{code}\nprint(time.perf_counter() - t0)\n"
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, env=child_env()
    ).stdout
    return float(out.split()[-1])


def child_env() -> dict:
    """This process's environment without `JAX_COMPILATION_CACHE_DIR`: a first call compiles."""
    return {k: v for k, v in os.environ.items() if k != "JAX_COMPILATION_CACHE_DIR"}


def run(code: str) -> float:
    script = SETUP + f"t0 = time.perf_counter()\n{code}\nprint(time.perf_counter() - t0)\n"
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, env=child_env()
    ).stdout
    return float(out.split()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", metavar="PATH")
    args = ap.parse_args(argv)
    load_before = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    rows = {name: statistics.median(run(code) for _ in range(args.repeats))
            for name, code in CASES.items()}  # fmt: skip
    later = subprocess.run(
        [sys.executable, "-c", SETUP + LATER],
        capture_output=True,
        text=True,
        check=True,
        env=child_env(),
    ).stdout.split()
    rows["couette: later solve"], rows["riser: later solve"] = map(float, later)
    import tempfile

    for name, code in CACHED.items():
        with tempfile.TemporaryDirectory() as cache:
            cached_run(code, cache)  # fills the cache
            rows[name] = statistics.median(cached_run(code, cache) for _ in range(args.repeats))
    sizes = subprocess.run(
        [sys.executable, "-c", SETUP + SIZES], capture_output=True, text=True, check=True,
        env=child_env(),
    ).stdout.split()  # fmt: skip
    program = {sizes[i]: {"jaxpr_eqns": int(sizes[i + 1]), "stablehlo_lines": int(sizes[i + 2])}
               for i in range(0, len(sizes), 3)}  # fmt: skip
    load = (os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan"), load_before)
    print(f"First calls, fresh processes, median of {args.repeats}; {platform.machine()}, "
          f"{os.cpu_count()} cores, load average {load[1]:.2f} before, {load[0]:.2f} after "
          "(timings are comparable only at a similar load)")  # fmt: skip
    for name, t in rows.items():
        unit = f"{1e3 * t:8.1f} ms" if "later" in name else f"{t:8.2f} s "
        print(f"  {name:<52s} {unit}")
    for solver, sz in program.items():
        print(f"  {solver}: program of the first solve: {sz['jaxpr_eqns']} jaxpr equations, "
              f"{sz['stablehlo_lines']} StableHLO lines")  # fmt: skip
    for solver in ("couette", "riser"):
        base = rows[f"{solver}: first solve in the caller's jit (baseline)"]
        print(f"  {solver}: baseline / first solve = {base / rows[f'{solver}: first solve']:.2f}")
    if args.json:
        with open(args.json, "w") as f:
            averages = {"before": load[1], "after": load[0]}
            doc = {"repeats": args.repeats, "seconds": rows, "load_average": averages,
                   "program": program}  # fmt: skip
            json.dump(doc, f, indent=2)


if __name__ == "__main__":
    main()
