"""The duct scene's speed (issue 25): compile and solve times, cost per Newton iteration;
with ``--orders`` the observed orders of `dp/dz` and of the wall slip under refinement.

Usage: ``python benchmarks/bench_duct.py [--sizes 32 64 128] [--repeats 3]
[--linear-solver auto|direct|krylov ...] [--orders] [--json PATH]``: each size with each
linear solver given (default `auto`, the library's choice by size). ``--repeats 0`` runs the
first call only: its "later solve" and cost per iteration are then the first call's,
compilation included (no speed figure; for ``--orders``).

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

``--orders`` (sizes doubling, at least three): from each three successive grids `n, 2n, 4n`
the observed order `log2(|f_n - f_2n| / |f_2n - f_4n|)` of `dp/dz`, of the mean slip along
the `x` wall (`sum h v_s / b`, a functional defined on every grid) and of the mid-wall slip
(the `x` wall's slip extrapolated to `y = 0` by the symmetry row's `(9 v_1 - v_2)/8`).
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
times = [first]
for _ in range({repeats}):
    t = time.perf_counter()
    s = duct.solve_duct(*args, n_cells=n, linear_solver="{solver}")
    s.pressure_gradient.block_until_ready()
    times.append(time.perf_counter() - t)
later = statistics.median(times[1:] or times)
slip = s.x_wall_slip[0]
print(json.dumps(dict(n=n, unknowns=4 * (n + 2) ** 2 + 2, first=first, later=later,
                      iterations=int(s.iterations), converged=bool(s.converged),
                      dpdz=float(s.pressure_gradient), mean_slip=float(slip.mean()),
                      mid_slip=float((9 * slip[0] - slip[1]) / 8),
                      per_iteration=later / max(int(s.iterations), 1))))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[32, 64, 128])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--linear-solver", nargs="+", default=["auto"],
                        choices=["auto", "direct", "krylov"])  # fmt: skip
    parser.add_argument(
        "--orders",
        action="store_true",
        help="observed orders of dp/dz and the wall slip (sizes doubling)",
    )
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
    if opts.orders:
        _orders(rows, opts.linear_solver)
    if opts.json:
        with open(opts.json, "w") as f:
            json.dump(rows, f, indent=1)


def _orders(rows, solvers) -> None:
    """Observed orders from each three successive (doubling) grids, per linear solver."""
    import math

    for solver in solvers:
        mine = sorted((r for r in rows if r["linear_solver"] == solver), key=lambda r: r["n"])
        for key in ("dpdz", "mean_slip", "mid_slip"):
            values = "  ".join(f"{r['n']}^2: {r[key]:.10g}" for r in mine)
            print(f"{solver} {key}: {values}")
            for a, b, c in zip(mine, mine[1:], mine[2:], strict=False):
                if not (b["n"] == 2 * a["n"] and c["n"] == 2 * b["n"]):
                    continue
                d1, d2 = abs(a[key] - b[key]), abs(b[key] - c[key])
                p = math.log2(d1 / d2) if d1 > 0 and d2 > 0 else float("nan")
                print(
                    f"  observed order {a['n']}-{b['n']}-{c['n']}: {p:.2f} "
                    f"(differences {d1:.3g}, {d2:.3g})"
                )


if __name__ == "__main__":
    main()
