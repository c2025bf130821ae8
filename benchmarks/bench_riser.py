"""Benchmark the riser solver: first call in a fresh process (compilation included), its
gradient, and solves after compilation.

Usage: ``python benchmarks/bench_riser.py [--cells 100] [--json PATH]``. Run it in a fresh
process: the first-call times include tracing and XLA compilation (float64, CPU). Later times
are medians of several repeats.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

T_START = time.perf_counter()

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

jax.config.update("jax_enable_x64", True)

from jaxbc.riser import Gas, Material, RiserFlow, Wall, solve_riser  # noqa: E402

T_IMPORT = time.perf_counter() - T_START

FLOW = RiserFlow(radius=0.015, solids_flux=20.0, gas_flux=6.0)  # U_g = 5 m/s in air
GAS = Gas()
MAT = Material(e=0.9, d_p=1.5e-4, rho_p=1500.0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cells", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--json", metavar="PATH")
    ap.add_argument("--eager-grad", action="store_true", help="grad without an outer jit")
    args = ap.parse_args(argv)
    n = args.cells

    def solve(phi):
        return solve_riser(FLOW, GAS, MAT, Wall(phi=phi, e_w=0.9), n_cells=n)

    def dpdz(phi):
        return solve(phi).pressure_gradient

    t0 = time.perf_counter()
    s = jax.block_until_ready(solve(0.1))
    first = time.perf_counter() - t0
    grad = jax.grad(dpdz) if args.eager_grad else jax.jit(jax.grad(dpdz))
    t0 = time.perf_counter()
    jax.block_until_ready(grad(0.1))
    first_grad = time.perf_counter() - t0

    def timed(fn, x):
        ts = []
        for i in range(args.repeats):
            t = time.perf_counter()
            jax.block_until_ready(fn(x + 1e-3 * i))
            ts.append(time.perf_counter() - t)
        return statistics.median(ts)

    out = dict(
        cells=n,
        iterations=int(s.iterations),
        import_s=T_IMPORT,
        first_solve_s=first,
        first_gradient_s=first_grad,
        solve_s=timed(solve, 0.1),
        gradient_s=timed(grad, 0.1),
        cpu=platform.processor() or platform.machine(),
        cores=os.cpu_count(),
        load=os.getloadavg()[0],
        jax=jax.__version__,
    )
    for k, v in out.items():
        print(f"{k:18s} {v:.4g}" if isinstance(v, float) else f"{k:18s} {v}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return jnp.asarray(0)


if __name__ == "__main__":
    main()
