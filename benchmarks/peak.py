"""This CPU's measured peak, for the fraction of it an elementwise evaluation reaches.

Two probes, both run by XLA as jaxbc's evaluators are (jitted elementwise loops), float64 and
float32, medians of `--repeats`:

- **arithmetic** (FMA): a `DOT_N x DOT_N` matrix product (XLA's CPU library, fused
  multiply-adds on every vector lane of both cores): floating-point operations per second.
  An elementwise loop cannot do better; `ops_per_point` counts an evaluator's loop in HLO
  operations (a multiply-add is 2, as in the product's count);
- **memory** (STREAM triad): `a = b + s * c` on arrays of 2^24 elements, far beyond the
  caches: bytes per second (3 arrays moved).

`ops_per_point(fn, x)` counts the elementwise operations of the compiled loops of `fn` at `x`
(the instructions of its fused computations, parameters and constants not counted), a figure
that does not depend on the machine's load.

Usage: python benchmarks/peak.py [--repeats 7]
"""

from __future__ import annotations

import argparse
import re

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402

from jaxbc.apps.bench import median_time  # noqa: E402  (shared timers)

DOT_N = 1024
_STREAM_N = 1 << 24


def fma_peak(dtype, repeats=7):
    """Floating-point operations per second of a `DOT_N x DOT_N` matrix product."""
    f = jax.jit(jnp.matmul)
    a = jnp.ones((DOT_N, DOT_N), dtype)
    t = median_time(lambda: f(a, a), repeats)
    return 2.0 * DOT_N**3 / t


def stream_triad(dtype, repeats=7):
    """Bytes per second of `a = b + s c` on arrays far larger than the caches."""
    f = jax.jit(lambda b, c: b + 3.0 * c)
    b = jnp.ones(_STREAM_N, dtype)
    c = jnp.ones(_STREAM_N, dtype)
    t = median_time(lambda: f(b, c), repeats)
    return 3 * _STREAM_N * jnp.dtype(dtype).itemsize / t


_SKIP = re.compile(r"=\s*\S+\s+(parameter|constant|bitcast|tuple|get-tuple-element)\(")


def ops_per_point(fn, *args):
    """Elementwise operations per point of the loops XLA compiles for `fn(*args)`: the
    instructions of every fused computation over the points' shape (tables and scalars
    aside), as counted in the optimised HLO."""
    n = args[-1].size
    txt = jax.jit(fn).lower(*args).compile().as_text()
    comps = re.split(r"\n(?=\S)", txt)
    total = 0
    for c in comps:
        if not c.startswith("%fused") and not c.startswith("%wrapped"):
            continue
        root = [ln for ln in c.splitlines() if "ROOT" in ln]
        if not root or f"[{n}" not in root[0]:
            continue
        for ln in c.splitlines()[1:]:
            if "=" in ln and f"[{n}" in ln and not _SKIP.search(ln):
                total += 1
    return total


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=7)
    args = p.parse_args(argv)
    for dt in (jnp.float64, jnp.float32):
        fma = fma_peak(dt, args.repeats)
        bw = stream_triad(dt, args.repeats)
        print(
            f"{jnp.dtype(dt).name}: {fma / 1e9:.1f} GFLOP/s (matrix product), "
            f"STREAM triad {bw / 1e9:.1f} GB/s"
        )


if __name__ == "__main__":
    main()
