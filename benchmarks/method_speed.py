"""Throughput of the exact closed form and the quadrature (values, and values with both partials).

The rows of ``python -m jaxbc bench`` (:func:`jaxbc.apps.bench.jax_row`: one compiled program,
medians of repeats after compilation) for the methods the README's table quotes, without the
peers and wall models, so that it runs in a few minutes. The machine's load (1-minute average)
is printed before and after: absolute speeds on a shared CPU vary with it, ratios in one run
much less.

Usage: python benchmarks/method_speed.py [--points 1000000] [--law-points 20000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import os

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

from jaxbc.apps.bench import error_set, jax_row, law_set  # noqa: E402
from jaxbc.exact import phi_prime_exact  # noqa: E402
from jaxbc.quadrature import phi_prime_quadrature  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--points", type=float, default=1e6)
    p.add_argument("--law-points", type=float, default=2e4)
    p.add_argument("--repeats", type=int, default=5)
    a = p.parse_args()
    n, m = int(a.points), int(a.law_points)
    rng = np.random.default_rng(0)  # the points of `python -m jaxbc bench`
    pts = (rng.uniform(0, 10, n), 10 ** rng.uniform(-1, 1, n))
    law_pts = (pts[0][:m], pts[1][:m])
    R, K = error_set()
    ref = np.asarray(phi_prime_exact(R, K))
    print(f"load before: {os.getloadavg()[0]:.1f} ({os.cpu_count()} CPUs)", flush=True)
    rows = [jax_row("exact", phi_prime_exact, R, K, ref, pts, a.repeats)]
    f = lambda r, k: phi_prime_quadrature(r, k, nodes=24)  # noqa: E731
    rows.append(jax_row("quadrature rigid planar n=24", f, R, K, ref, pts, a.repeats))
    for law, kin in (("wu", "planar"), ("rigid", "full"), ("wu", "full")):
        r, k, lref = law_set(law, kin)
        f = lambda x, y, law=law, kin=kin: phi_prime_quadrature(  # noqa: E731
            x, y, law=law, kinematics=kin, nodes=24
        )
        rows.append(jax_row(f"quadrature {law} {kin} n=24", f, r, k, lref, law_pts, a.repeats))
    # the exact row is its own reference here (4.4e-16 from mpmath: tests/test_doc_figures.py)
    err = lambda row: "-" if row is rows[0] else f"{row['max_rel_err']:.2g}"  # noqa: E731
    for row in rows:
        print(
            f"{row['method']:32s} err {err(row)}  values/s {row['values_per_s']:.2g}"
            f"  values+partials/s {row['values_grads_per_s']:.2g}"
            f"  ({row['values_per_s'] / rows[0]['values_per_s']:.3g}x exact)",
            flush=True,
        )
    print(
        f"load after: {os.getloadavg()[0]:.1f}; points {n} ({m} for Wu and full), "
        f"medians of {a.repeats}"
    )


if __name__ == "__main__":
    main()
