"""Print `phi'` on a small `(r, k)` table by every available method, with its error and speed.

Errors are measured against the shipped 40-digit mpmath evaluation of the integral definition
(`jaxbc/data/rigid_planar_reference.json`: 182 points, `0 <= r <= 1000`,
`1e-4 <= k <= 1000`), over all of it and over `0.05 <= k <= 10`, where Eq. 44 was fitted;
speed is the throughput on `10^5` points after compilation, median of 3 runs. Usage:
`python -m jaxbc.table [--json]` (or `python -m jaxbc table [--json]`).
"""

from __future__ import annotations

import json
import pathlib
import time

import numpy as np

R_VALUES = (0.0, 0.1, 0.3, 1.0, 3.0, 10.0)
K_VALUES = (0.1, 0.5, 0.95, 3.0, 10.0)
REFERENCE = "rigid_planar_reference.json"


def _throughput(fn, n=100_000, k_max=10.0):
    import jax
    import jax.numpy as jnp

    rng = np.random.default_rng(0)
    r = jnp.asarray(rng.uniform(0.0, 5.0, n))
    k = jnp.asarray(rng.uniform(0.01, k_max, n))
    f = jax.jit(fn)
    jax.block_until_ready(f(r, k))
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        jax.block_until_ready(f(r, k))
        times.append(time.perf_counter() - t0)
    return n / float(np.median(times))


METHODS = ("exact", "quadrature", "surrogate", "fit", "series")


def compute(progress=None):
    """Return the table as a dict: grid, values per method, max relative error, throughput.

    `progress(name)`, if given, is called as each method of :data:`METHODS` is done.
    """
    import jaxbc
    from jaxbc.methods import as_method

    r, k = (a.ravel() for a in np.meshgrid(R_VALUES, K_VALUES, indexing="ij"))
    ref = json.loads((pathlib.Path(jaxbc.__file__).parent / "data" / REFERENCE).read_text())
    rr = np.array([float(row["r"]) for row in ref["rows"]])
    kr = np.array([float(row["k"]) for row in ref["rows"]])
    phi_ref = np.array([float(row["phi"]) for row in ref["rows"]])
    fitted = (kr >= 0.05) & (kr <= 10)
    out = {"r": r.tolist(), "k": k.tolist(), "methods": {}}
    for m in (as_method(name, "rigid", "planar") for name in METHODS):
        lo, hi = m.k_range("rigid")

        def inside(kk, m=m, lo=lo, hi=hi):
            return (kk >= lo) & ((kk < hi) if m.k_hi_open else (kk <= hi))

        def fn(a, b, m=m):
            return jaxbc.effective_specularity(a, b, method=m)

        ok = inside(kr)
        rel = np.abs(np.asarray(fn(rr[ok], kr[ok])) / phi_ref[ok] - 1.0)
        ok_fit = fitted[ok]
        vals = np.full(r.shape, np.nan)
        vals[inside(k)] = np.asarray(fn(r[inside(k)], k[inside(k)]))
        out["methods"][m.name] = {
            "k_range": [lo, hi if np.isfinite(hi) else None],  # null: unbounded (strict JSON)
            "values": [None if np.isnan(v) else float(v) for v in vals],
            "max_rel_error": float(np.max(rel)),
            "max_rel_error_fitted_range": float(np.max(rel[ok_fit])) if ok_fit.any() else None,
            "points_per_s": _throughput(fn, k_max=min(hi, 10.0) * (0.99 if m.k_hi_open else 1)),
        }
        if progress is not None:
            progress(m.name)
    return out


def _cell(v) -> str:
    return f"{'-':>12s}" if v is None else f"{v:12.6g}"


def render(table) -> str:
    """Format :func:`compute`'s result as text."""
    methods = list(table["methods"])
    lines = ["phi'(r, k), rigid body, planar step (Li & Benyahia 2012, Eq. 39-44); float64", ""]
    head = f"{'r':>6s} {'k':>6s} " + " ".join(f"{m:>12s}" for m in methods)
    lines += [head, "-" * len(head)]
    for i, (r, k) in enumerate(zip(table["r"], table["k"], strict=True)):
        vals = " ".join(_cell(table["methods"][m]["values"][i]) for m in methods)
        lines.append(f"{r:6g} {k:6g} {vals}")
    lines += [
        "",
        "(-: outside the method's stated range of k, where it raises ValueError)",
        "",
        "max relative error against 40-digit quadrature of the integral definition",
        f"{'method':>12s} {'k range':>12s} {'all in range':>12s} {'0.05<=k<=10':>12s}"
        f" {'Mpoints/s':>10s}",
    ]
    for m in methods:
        d = table["methods"][m]
        lo, hi = d["k_range"]
        hi = np.inf if hi is None else hi
        fr = d["max_rel_error_fitted_range"]
        lines.append(
            f"{m:>12s} {f'[{lo:g}, {hi:g}]':>12s} {d['max_rel_error']:12.2e}"
            f" {'-' if fr is None else f'{fr:.2e}':>12s} {d['points_per_s'] / 1e6:10.2f}"
        )
    return "\n".join(lines)


def execute(args) -> int:
    """Compute and print the table for parsed `args`; return the exit status."""
    import jax

    from jaxbc.apps.arguments import progress_bar

    jax.config.update("jax_enable_x64", True)  # an application, not the library
    with progress_bar(
        args.quiet, total=len(METHODS), desc=f"table: {METHODS[0]}", unit="method"
    ) as bar:

        def done(name):  # the bar names the method under way
            bar.update()
            bar.set_description_str(f"table: {METHODS[min(bar.n, len(METHODS) - 1)]}")

        table = compute(progress=done)
    print(json.dumps(table) if args.json else render(table))
    return 0
