"""Batched solves against single ones: ``jax.jit(jax.vmap(solve))`` over many walls (issue 16).

Usage: ``python benchmarks/batch.py [--batch 256] [--cells 200] [--riser-cells 100]
[--options default|fast] [--chunk K] [--scenes couette,riser] [--quick] [--json PATH]``.

Each measurement runs in a fresh Python process (imports excluded), float64, CPU:

- **single**: the first top-level call of the solver (tracing, compilation with the solvers'
  own options, one solve) and a later solve (median of 7, 3 with `--quick`);
- **batch**: `jax.jit(jax.vmap(solve))` over `--batch` walls, `mu` from 0.1 to 0.6
  (`Wall(mu, e_w=0.9, method="exact")` on both Couette walls; the riser's wall; with
  `--chunk K`, `jax.lax.map(solve, mus, batch_size=K)` instead: a scan over chunks of `K`
  walls, each a `vmap`: a chunk's Newton loop waits only for its own slowest wall; the
  solvers' `vmap` rule does the same in chunks of 32), its first call split into tracing,
  lowering, XLA compilation and the first run, then later runs (median of 3, 2 with
  `--quick`) per solve. `--chunk -1` times the solvers' own batched solve instead (the wall
  given an array of `mu`; its first call is not split). `--options fast` compiles the batch with the
  solvers' `FAST_COMPILE_OPTIONS` (`jax.jit(..., compiler_options=...)`), `default` with
  XLA's defaults (what a user's own `jit` gets).

Printed: the times, the StableHLO size of the batch program, the Newton iterations across the
batch (a batched `while_loop` runs until its slowest entry converges) and the two ratios of
the targets: batch time per solve / single later solve (target <= 0.15) and batch compile and
first run / single first call (target <= 1.5). Couette: 200 cells; riser: 100 cells, mode (b).

Every child compiles: `JAX_COMPILATION_CACHE_DIR` is dropped from the children's environment,
so no persistent compilation cache (the test suite's, or one set by the caller) is read.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys

SETUP = """
import json, time, statistics, jax, numpy as np
jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp
from jaxbc import couette, riser
from jaxbc._src.solvers.compile import FAST_COMPILE_OPTIONS, FUSION_OFF_OPTIONS
N_CELLS = {cells}
RISER_CELLS = {riser_cells}
RF = riser.RiserFlow(radius=0.015, solids_flux=20.0, gas_flux=6.0)
R = dict(flow=RF, gas=riser.Gas(rho=1.2, mu=1.8e-5),
         material=riser.Material(e=0.9, d_p=1.5e-4, rho_p=1500.0), n_cells=RISER_CELLS)
C = dict(flow=couette.CouetteFlow(), material=couette.Material(), n_cells=N_CELLS)

def couette_solve(mu):
    wall = couette.Wall(mu=mu, e_w=0.9, method="exact")
    return couette.solve_couette(bottom=wall, top=wall, throw=False, **C)

def riser_solve(mu):
    return riser.solve_riser(wall=riser.Wall(mu=mu, e_w=0.9, method="exact"), throw=False, **R)

SOLVE = dict(couette=couette_solve, riser=riser_solve)[{scene!r}]
OUTPUT = dict(couette=lambda s: s.slip[0], riser=lambda s: s.pressure_gradient)[{scene!r}]

def median_time(f, reps):
    ts = []
    for _ in range(reps):
        t = time.perf_counter(); jax.block_until_ready(f()); ts.append(time.perf_counter() - t)
    return statistics.median(ts)
"""

SINGLE = """
t = time.perf_counter()
s = jax.block_until_ready(SOLVE(0.3))
first = time.perf_counter() - t
later = median_time(lambda: SOLVE(0.3), {repeats})
middle = SOLVE(jnp.linspace(0.1, 0.6, {batch})[{batch} // 2])  # the batch's middle entry
print(json.dumps(dict(first_call=first, later_solve=later, converged=bool(s.converged),
                      iterations=int(s.iterations), middle_output=float(OUTPUT(middle)))))
"""

BATCHED_FIELDS = """
mus = jnp.linspace(0.1, 0.6, {batch})
t0 = time.perf_counter()
s = jax.block_until_ready(SOLVE(mus))  # a batched field: the solvers' own batched solve
first = time.perf_counter() - t0
later = median_time(lambda: SOLVE(mus), {repeats})
it = np.asarray(s.iterations)
print(json.dumps(dict(
    trace=float("nan"), lower=float("nan"), compile=float("nan"), first_run=float("nan"),
    compile_and_first_run=first, later_run=later, later_per_solve=later / {batch},
    stablehlo_lines=0,
    all_converged=bool(np.all(np.asarray(s.converged))),
    failed_mu=[float(m) for m in np.asarray(mus)[~np.asarray(s.converged)]],
    iterations=dict(min=int(it.min()), median=float(np.median(it)), max=int(it.max())),
    middle_output=float(OUTPUT(jax.tree_util.tree_map(lambda a: a[{batch} // 2], s))),
)))
"""

BATCH = """
mus = jnp.linspace(0.1, 0.6, {batch})
options = dict(default=None, fast=FAST_COMPILE_OPTIONS, fusion_off=FUSION_OFF_OPTIONS)[{options!r}]
chunk = {chunk}
if chunk:  # a scan over chunks of `chunk` walls, each chunk a vmap
    batched = lambda m: jax.lax.map(SOLVE, m, batch_size=chunk if chunk > 1 else None)
else:
    batched = jax.vmap(lambda mu: SOLVE(mu))
f = jax.jit(batched, compiler_options=options)
t0 = time.perf_counter()
traced = f.trace(mus)
t1 = time.perf_counter()
lowered = traced.lower()
t2 = time.perf_counter()
compiled = lowered.compile()
t3 = time.perf_counter()
s = jax.block_until_ready(compiled(mus))
t4 = time.perf_counter()
later = median_time(lambda: compiled(mus), {repeats})
it = np.asarray(s.iterations)
print(json.dumps(dict(
    trace=t1 - t0, lower=t2 - t1, compile=t3 - t2, first_run=t4 - t3,
    compile_and_first_run=t4 - t0, later_run=later, later_per_solve=later / {batch},
    stablehlo_lines=len(lowered.as_text().splitlines()),
    all_converged=bool(np.all(np.asarray(s.converged))),
    failed_mu=[float(m) for m in np.asarray(mus)[~np.asarray(s.converged)]],
    iterations=dict(min=int(it.min()), median=float(np.median(it)), max=int(it.max())),
    middle_output=float(OUTPUT(jax.tree_util.tree_map(lambda a: a[{batch} // 2], s))),
)))
"""


def child_env() -> dict:
    """This process's environment without `JAX_COMPILATION_CACHE_DIR`: a first call compiles."""
    return {k: v for k, v in os.environ.items() if k != "JAX_COMPILATION_CACHE_DIR"}


def child(code: str, **fmt) -> dict:
    script = SETUP.format(**fmt) + code.format(**fmt)
    res = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=child_env()
    )
    if res.returncode:
        raise RuntimeError(f"benchmark child failed:\n{res.stderr[-4000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def measure(scene: str, args) -> dict:
    fmt = dict(scene=scene, cells=args.cells, riser_cells=args.riser_cells,
               batch=args.batch, options=args.options, chunk=args.chunk)  # fmt: skip
    single = child(SINGLE, repeats=3 if args.quick else 7, **fmt)
    code = BATCHED_FIELDS if args.chunk < 0 else BATCH
    batch = child(code, repeats=2 if args.quick else 3, **fmt)
    # the batch's middle entry against the same wall solved alone (top-level, other options)
    one, many = single["middle_output"], batch["middle_output"]
    return dict(
        single=single,
        batch=batch,
        rel_diff_vs_single=abs(many - one) / abs(one),
        ratios=dict(
            per_solve=batch["later_per_solve"] / single["later_solve"],
            compile=batch["compile_and_first_run"] / single["first_call"],
        ),
    )


TARGETS = dict(per_solve=0.15, compile=1.5)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--batch", type=int, default=256, help="walls in the batch (256)")
    ap.add_argument("--cells", type=int, default=200, help="Couette cells (200)")
    ap.add_argument("--riser-cells", type=int, default=100, help="riser cells (100)")
    ap.add_argument("--options", choices=("default", "fast", "fusion_off"), default="default",
                    help="XLA options of the batch's jit (default: XLA's)")  # fmt: skip
    ap.add_argument("--chunk", type=int, default=0,
                    help="0: jax.vmap over the batch (default); K >= 1: jax.lax.map, "
                    "batch_size=K (a scan over chunks of K walls; 1: one by one); -1: the "
                    "solvers' own batched solve (a wall with an array of mu)")  # fmt: skip
    ap.add_argument("--scenes", default="couette,riser", help="comma-separated")
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    ap.add_argument("--json", metavar="PATH", help="write the results as JSON ('-': stdout)")
    args = ap.parse_args(argv)
    scenes = [s for s in args.scenes.split(",") if s]
    results = {scene: measure(scene, args) for scene in scenes}
    out = sys.stderr if args.json == "-" else sys.stdout
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"Batched solves, fresh processes, float64, {platform.machine()}, "
          f"{os.cpu_count()} cores, load {load:.2f}; batch {args.batch}, "
          f"batch options {args.options}, chunk {args.chunk}", file=out)  # fmt: skip
    for scene, r in results.items():
        s, b, q = r["single"], r["batch"], r["ratios"]
        cells = args.cells if scene == "couette" else args.riser_cells
        print(f"  {scene} ({cells} cells)", file=out)
        print(f"    single: first call {s['first_call']:.2f} s, later solve "
              f"{1e3 * s['later_solve']:.1f} ms", file=out)  # fmt: skip
        parts = f"trace {b['trace']:.2f}, lower {b['lower']:.2f}, XLA {b['compile']:.2f}"
        size = f"{b['stablehlo_lines']} StableHLO lines"
        print(f"    batch:  compile + first run {b['compile_and_first_run']:.2f} s ({parts}, "
              f"run {b['first_run']:.2f}); {size}", file=out)  # fmt: skip
        print(f"            later run {b['later_run']:.2f} s = {1e3 * b['later_per_solve']:.2f} "
              f"ms per solve; iterations {b['iterations']}", file=out)  # fmt: skip
        if not b["all_converged"]:
            print(f"    not converged: {len(b['failed_mu'])} walls, mu = {b['failed_mu'][:8]}: "
                  "the batched loop ran to their iteration limit", file=out)  # fmt: skip
        print(f"    batch vs single solve, middle entry: rel. difference "
              f"{r['rel_diff_vs_single']:.1e}", file=out)  # fmt: skip
        for name, target in TARGETS.items():
            ok = "met" if q[name] <= target else "not met"
            print(f"    ratio {name}: {q[name]:.3f} (target <= {target}: {ok})", file=out)
    if args.json:
        doc = dict(
            batch=args.batch, cells=args.cells, riser_cells=args.riser_cells,
            options=args.options, chunk=args.chunk, quick=args.quick, load=load,
            targets=TARGETS,
            scenes=results,
        )  # fmt: skip
        if args.json == "-":
            print(json.dumps(doc, indent=2))
        else:
            with open(args.json, "w") as f:
                json.dump(doc, f, indent=2)


if __name__ == "__main__":
    main()
