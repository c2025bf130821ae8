"""The duct scene's speed (issue 25): compile and solve times, cost per Newton iteration.

Usage: ``python benchmarks/bench_duct.py [--sizes 32 64 128] [--repeats 3]
[--linear-solver auto|direct|krylov ...] [--json PATH]``: each size with each linear solver
given (default `auto`, the library's choice by size).

Each grid size `n` (a quarter section of `n x n` cells, the documented square duct: `a = b =
15 mm`, `W_s = 20`, `W_g = 6 kg/m^2/s`, `Wall(phi=0.1, e_w=0.9)`, float64, CPU) runs in a
fresh Python process (imports excluded, no persistent compilation cache):

- **first call**: the first top-level :func:`jaxbc.duct.solve_duct` (tracing, compilation
  with the solvers' options, one solve);
- **later solve**: the median of `--repeats` later solves (compiled);
- **per Newton iteration**: the later solve over its Newton iterations (accepted and
  rejected steps), against the number of unknowns `4 (n + 2)^2 + 2`.

Printed with the load average (1 min) before and after each child: absolute times on a
shared machine are only comparable within one run. The fitted exponent of the cost per
iteration against the unknowns is printed at the end (the issue's target: at most 1.3).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

CHILD = """
import json, statistics, time, jax
jax.config.update("jax_enable_x64", True)
from jaxbc import duct
n = {n}
flow = duct.DuctFlow(half_width_x=0.015, half_width_y=0.015, solids_flux=20.0, gas_flux=6.0)
args = (flow, duct.Gas(rho=1.2, mu=1.8e-5), duct.Material(e=0.9, d_p=1.5e-4, rho_p=1500.0),
        duct.Wall(phi=0.1, e_w=0.9))
t = time.perf_counter()
s = duct.solve_duct(*args, n_cells=n, linear_solver="{solver}")
s.pressure_gradient.block_until_ready()
first = time.perf_counter() - t
times = []
for _ in range({repeats}):
    t = time.perf_counter()
    s = duct.solve_duct(*args, n_cells=n, linear_solver="{solver}")
    s.pressure_gradient.block_until_ready()
    times.append(time.perf_counter() - t)
later = statistics.median(times)
print(json.dumps(dict(n=n, unknowns=4 * (n + 2) ** 2 + 2, first=first, later=later,
                      iterations=int(s.iterations), converged=bool(s.converged),
                      dpdz=float(s.pressure_gradient),
                      per_iteration=later / max(int(s.iterations), 1))))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[32, 64, 128])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--linear-solver", nargs="+", default=["auto"],
                        choices=["auto", "direct", "krylov"])  # fmt: skip
    parser.add_argument("--json", default=None)
    opts = parser.parse_args()
    env = {k: v for k, v in os.environ.items() if k != "JAX_COMPILATION_CACHE_DIR"}
    rows = []
    for solver, n in [(s, n) for s in opts.linear_solver for n in opts.sizes]:
        load_before = os.getloadavg()[0]
        child = CHILD.format(n=n, repeats=opts.repeats, solver=solver)
        out = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True,
                             env=env, check=True)  # fmt: skip
        row = json.loads(out.stdout.strip().splitlines()[-1])
        row["load"], row["linear_solver"] = (load_before, os.getloadavg()[0]), solver
        rows.append(row)
        print(f"{solver:6s} {n:4d}^2 quarter, {row['unknowns']:6d} unknowns: first call "
              f"{row['first']:7.2f} s,"
              f" later solve {row['later']:7.3f} s ({row['iterations']} Newton iterations, "
              f"{row['per_iteration']:.3f} s each), converged {row['converged']}, dp/dz "
              f"{row['dpdz']:.3f} Pa/m; load {row['load'][0]:.1f} -> {row['load'][1]:.1f}",
              flush=True)  # fmt: skip
    for solver in opts.linear_solver:
        mine = [r for r in rows if r["linear_solver"] == solver]
        if len(mine) > 1:
            import numpy as np

            k = np.polyfit(np.log([r["unknowns"] for r in mine]),
                           np.log([r["per_iteration"] for r in mine]), 1)[0]  # fmt: skip
            print(f"{solver}: cost per Newton iteration ~ unknowns^{k:.2f} "
                  f"({opts.sizes[0]}^2 to {opts.sizes[-1]}^2)")  # fmt: skip
    if opts.json:
        with open(opts.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
