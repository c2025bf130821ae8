"""Speed of the exact phi' (rigid body, planar) against NumPy/SciPy evaluating the same formula.

Ratios are measured in one run: medians of several repeats, after compilation.

Usage: python benchmarks/bench_exact.py [--n 1000000] [--repeats 7] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from speed_vs_error import median_time, phi_numpy  # noqa: E402  (same folder)

from jaxbc.exact import phi_prime_exact  # noqa: E402

FIRST_CALL = """
import time
t0 = time.perf_counter()
import jax
jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp
r = jax.block_until_ready(jnp.linspace(0.0, 5.0, 1000))  # JAX's own start-up ends here
t1 = time.perf_counter()
from jaxbc.exact import phi_prime_exact
t2 = time.perf_counter()
jax.block_until_ready(phi_prime_exact(r, 2.0))
t3 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2)
"""


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=10**6)
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--json", type=str, default=None)
    args = p.parse_args(argv)

    rng = np.random.default_rng(0)
    r = rng.uniform(1e-3, 5.0, args.n)
    k = rng.uniform(0.01, 10.0, args.n)
    rj, kj = jnp.asarray(r), jnp.asarray(k)

    value = jax.jit(phi_prime_exact)
    # Value and both partials as a user gets them from autodiff: one VJP pass, cotangent 1.
    both = jax.jit(
        lambda a, b: (lambda v, f: (v, f(jnp.ones_like(v))))(*jax.vjp(phi_prime_exact, a, b))
    )
    jax.block_until_ready(value(rj, kj))
    jax.block_until_ready(both(rj, kj))

    t_np = median_time(lambda: phi_numpy(r, k), args.repeats)
    t_val = median_time(lambda: value(rj, kj), args.repeats)
    t_both = median_time(lambda: both(rj, kj), args.repeats)
    out = subprocess.run([sys.executable, "-c", FIRST_CALL], capture_output=True, text=True)
    t_jax, t_import, t_first = (float(x) for x in out.stdout.split())

    rows = [
        ("numpy + scipy.special.owens_t (baseline)", t_np),
        ("jaxbc exact, value", t_val),
        ("jaxbc exact, value + d/dr + d/dk", t_both),
    ]
    print(f"{args.n:,} float64 points, r in [1e-3, 5], k in [0.01, 10]; median of {args.repeats}")
    print(f"{'method':44s} {'time [ms]':>10s} {'Mpoints/s':>10s} {'vs baseline':>12s}")
    for name, t in rows:
        print(f"{name:44s} {t * 1e3:10.1f} {args.n / t / 1e6:10.2f} {t_np / t:11.2f}x")
    print(f"value+gradients throughput / value throughput: {t_val / t_both:.2f}")
    print(
        f"first call, tracing + compilation + run (1000 points): {t_first:.2f} s"
        f" (import jaxbc {t_import:.2f} s, JAX's own start-up {t_jax:.2f} s)"
    )
    if args.json:
        doc = {
            "n": args.n,
            "seconds": {name: t for name, t in rows},
            "grad_over_value_throughput": t_val / t_both,
            "first_call_s": t_first,
            "import_s": t_import,
        }
        with open(args.json, "w") as fh:
            json.dump(doc, fh, indent=1)


if __name__ == "__main__":
    main()
