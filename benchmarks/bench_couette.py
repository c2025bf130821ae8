"""Benchmark the Couette solver: one solve, its gradient, vmap over a batch vs a Python loop.

Usage: ``python benchmarks/bench_couette.py [--cells 200] [--batch 64] [--json PATH]``.
The first call (tracing, compilation and one solve, in this fresh process) is timed once; every
other time is the median of several repeats after compilation (float64, CPU).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time

import jax
import jax.numpy as jnp
import numpy as np

jax.config.update("jax_enable_x64", True)

from jaxbc.couette import CouetteFlow, Material, Wall, solve_couette  # noqa: E402

FLOW = CouetteFlow(wall_speed=1.0, gap=0.02, alpha_mean=0.3)
MAT = Material()


def walls(p):
    """Wall pytrees from ``[mu_b, e_w_b, mu_t, e_w_t]``: exact phi' with spin, Eq. 43/44."""
    return (
        Wall(mu=p[0], e_w=p[1], method="exact", spin=True),
        Wall(mu=p[2], e_w=p[3], method="fit"),
    )


def timed(fn, *args, repeats=7):
    jax.block_until_ready(fn(*args))  # compile
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(*args))
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cells", type=int, default=200)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--json", metavar="PATH")
    args = ap.parse_args(argv)
    n = args.cells
    p0 = jnp.array([0.3, 0.9, 0.4, 0.85])

    def solve(p):
        return solve_couette(FLOW, MAT, *walls(p), n_cells=n)

    def wall_stress(p):  # output: shear stress on the walls
        return solve(p).wall_shear_stress[0]

    solve_jit = jax.jit(solve)
    grad_jit = jax.jit(jax.grad(wall_stress))
    t0 = time.perf_counter()
    jax.block_until_ready(solve_couette(FLOW, MAT, *walls(p0), n_cells=n))  # what a user waits
    first_call = time.perf_counter() - t0
    rows = {}
    rows["solve"] = timed(solve_jit, p0, repeats=args.repeats)
    rows["gradient (4 wall parameters)"] = timed(grad_jit, p0, repeats=args.repeats)
    s = solve_jit(p0)
    assert bool(s.converged)

    rng = np.random.default_rng(0)
    vsolve = jax.jit(jax.vmap(solve))
    reps = max(3, args.repeats // 2)
    # A batched while loop runs until its slowest member converges, so the spread of Newton
    # iterations matters: a moderate parameter range, and a wide one with a long tail.
    ranges = {
        "narrow": ([0.2, 0.8, 0.2, 0.8], [0.5, 0.95, 0.5, 0.95]),
        "wide": ([0.1, 0.7, 0.1, 0.7], [0.8, 1.0, 0.8, 1.0]),
    }
    iters = {}
    for name, (lo, hi) in ranges.items():
        lo, hi = np.array(lo), np.array(hi)
        batch = jnp.asarray(lo + (hi - lo) * rng.random((args.batch, 4)))
        t_vmap = timed(vsolve, batch, repeats=reps)
        out = vsolve(batch)
        assert bool(jnp.all(out.converged))
        iters[name] = np.asarray(out.iterations)
        rows[f"vmap, {name} range, per solve"] = t_vmap / args.batch
        if name == "narrow":
            t_loop = timed(lambda b: [solve_jit(p) for p in b], batch, repeats=reps)
            rows[f"Python loop, {name} range, per solve"] = t_loop / args.batch

    print(f"Couette solver, {n} cells, float64, {platform.processor() or platform.machine()}")
    print(f"  first call of solve_couette (compilation + solve): {first_call:.2f} s")
    print(f"  Newton iterations: {int(s.iterations)}")
    print(f"  {'case':<40s} {'time [ms]':>10s}")
    for k, v in rows.items():
        print(f"  {k:<40s} {1e3 * v:10.2f}")
    narrow = rows["vmap, narrow range, per solve"]
    loop = rows["Python loop, narrow range, per solve"]
    print(f"  vmap speed-up per solve (narrow): {loop / narrow:.1f}x")
    for name, it in iters.items():
        print(f"  Newton iterations, {name} batch: median {np.median(it):.0f}, max {it.max()}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(
                {
                    "cells": n,
                    "batch": args.batch,
                    "first_call_seconds": first_call,
                    "seconds": rows,
                    "iterations": int(s.iterations),
                    "batch_iterations": {k: v.tolist() for k, v in iters.items()},
                },
                f,
                indent=2,
            )


if __name__ == "__main__":
    main()
