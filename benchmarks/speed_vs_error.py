"""Speed versus error of the ways to compute phi'(r, k) (Eq. 39-44, docs/model.md).

One row per method and node count: the maximum relative error over a fixed (r, k) set (against
the exact closed form for the rigid body with the planar step, against the mpmath table
tests/data/law_reference.json otherwise), the throughput of values and of values with gradients
(d/dr, d/dk) on ``--points`` random points, and the compile time. Throughputs are medians of
``--repeats`` runs, all measured in the same process, so ratios between rows are meaningful.

Peers: scipy.integrate.quad per point (on a subset), the NumPy/SciPy closed form with
scipy.special.owens_t, quadax adaptive Gauss-Kronrod in JAX on the same integrand (on a subset),
Eq. 43 (method="fit"), and plain Gauss-Hermite on the even extension (a baseline, not shipped).

Usage: ``python benchmarks/speed_vs_error.py [--quick] [--json PATH] [--png PATH]``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from jax.scipy.special import erfc  # noqa: E402

import jaxbc  # noqa: E402
from jaxbc.exact import phi_prime_exact  # noqa: E402
from jaxbc.quadrature import phi_prime_quadrature  # noqa: E402

REF = Path(__file__).resolve().parents[1] / "tests" / "data" / "law_reference.json"
SQ2 = math.sqrt(2.0)


def error_set():
    """The fixed (r, k) set for the rigid planar rows: r in [0, 1000], k in [1e-3, 1000]."""
    r = np.concatenate([[0.0, 1e-6, 1e-3], np.logspace(-2, 3, 30)])
    k = np.logspace(-3, 3, 25)
    R, K = (a.ravel() for a in np.meshgrid(r, k))
    return R, K


def law_set(law, kin):
    d = json.loads(REF.read_text())
    rows = [x for x in d["values"] if x["law"] == law and x["kinematics"] == kin]
    f = lambda key: np.array([float(x[key]) for x in rows])  # noqa: E731
    return f("r"), f("k"), f("phi")


def median_time(fn, repeats):
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn())
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def jax_row(name, f, R, K, ref, pts, repeats, grads=True, dtype=jnp.float64):
    """Row for a JAX function f(r, k): error, throughput of values and of values+grads."""
    fj = jax.jit(f)
    t0 = time.perf_counter()
    compiled = fj.lower(jnp.asarray(pts[0], dtype), jnp.asarray(pts[1], dtype)).compile()
    compile_s = time.perf_counter() - t0
    got = np.asarray(fj(jnp.asarray(R, dtype), jnp.asarray(K, dtype)), np.float64)
    err = float(np.nanmax(np.abs(got / ref - 1)))
    if not np.all(np.isfinite(got)):
        err = float("nan")
    r, k = jnp.asarray(pts[0], dtype), jnp.asarray(pts[1], dtype)
    compiled(r, k)
    t = median_time(lambda: compiled(r, k), repeats)
    row = {"method": name, "max_rel_err": err, "values_per_s": r.size / t, "compile_s": compile_s}
    if grads:  # elementwise d/dr and d/dk by forward mode (two jvps): the cheap way for maps

        def vg(a, b):
            val, dr = jax.jvp(lambda x: f(x, b), (a,), (jnp.ones_like(a),))
            _, dk = jax.jvp(lambda y: f(a, y), (b,), (jnp.ones_like(b),))
            return val, dr, dk

        c2 = jax.jit(vg).lower(r, k).compile()
        c2(r, k)
        row["values_grads_per_s"] = r.size / median_time(lambda: c2(r, k), repeats)
    return row


# ---- peers on the same integrand: (2/7)(1/v) int_0^inf N(t) M(v, k t) dt, M = E[clip(w,-a,a)]


def _M_np(v, a):
    from scipy.special import ndtr

    n = lambda x: np.exp(-0.5 * x * x) / math.sqrt(2 * math.pi)  # noqa: E731
    return -a + (v + a) * ndtr(v + a) + n(v + a) - (v - a) * ndtr(v - a) - n(v - a)


def scipy_quad_row(R, K, ref, n_sub):
    from scipy.integrate import quad

    idx = np.linspace(0, R.size - 1, n_sub).astype(int)

    def one(r, k):
        v = math.sqrt(3) * abs(r)
        if v == 0:
            f = lambda t: math.exp(-t * t / 2) / math.sqrt(2 * math.pi) * math.erf(k * t / SQ2)  # noqa: E731
            return 2 / 7 * quad(f, 0, np.inf, epsabs=0, epsrel=1e-13, limit=200)[0]
        f = lambda t: math.exp(-t * t / 2) / math.sqrt(2 * math.pi) * _M_np(v, k * t)  # noqa: E731
        pts = [v / k] if k > 0 and v / k < 40 else None
        if pts:
            val = quad(f, 0, pts[0], epsabs=0, epsrel=1e-13, limit=200)[0]
            val += quad(f, pts[0], np.inf, epsabs=0, epsrel=1e-13, limit=200)[0]
        else:
            val = quad(f, 0, np.inf, epsabs=0, epsrel=1e-13, limit=200)[0]
        return 2 / 7 * val / v

    t0 = time.perf_counter()
    got = np.array([one(R[i], K[i]) for i in idx])
    t = time.perf_counter() - t0
    err = float(np.max(np.abs(got / ref[idx] - 1)))
    return {
        "method": f"scipy.integrate.quad (per point, {n_sub} pts)",
        "max_rel_err": err,
        "values_per_s": n_sub / t,
        "compile_s": 0.0,
    }


def phi_numpy(r, k):
    """docs/model.md's closed form in vectorised NumPy with ``scipy.special.owens_t`` (a peer)."""
    from scipy.special import erf, owens_t

    v = math.sqrt(3) * np.abs(r)
    c = 1 / np.sqrt(1 + k * k)
    n = np.exp(-0.5 * (c * v) ** 2) / math.sqrt(2 * math.pi)
    with np.errstate(all="ignore"):
        out = (2 / 7) * (
            2 * owens_t(c * v, k)
            + (k * erf(v / SQ2) / math.sqrt(2 * math.pi) - n / c * erf(k * c * v / SQ2)) / v
        )
    return np.where(v == 0, 2 * np.arctan(k) / (7 * math.pi), out)


def owens_t_row(R, K, ref, pts, repeats):
    f = phi_numpy
    got = f(R, K)
    err = float(np.nanmax(np.abs(got / ref - 1)))
    t = median_time(lambda: f(*pts), repeats)
    return {
        "method": "NumPy/SciPy closed form (owens_t)",
        "max_rel_err": err,
        "values_per_s": pts[0].size / t,
        "compile_s": 0.0,
    }


def quadax_row(R, K, ref, n_sub, repeats):
    import quadax

    def M(v, a):
        P = lambda x: 0.5 * erfc(-x / SQ2)  # noqa: E731
        N = lambda x: jnp.exp(-0.5 * x * x) / math.sqrt(2 * math.pi)  # noqa: E731
        return -a + (v + a) * P(v + a) + N(v + a) - (v - a) * P(v - a) - N(v - a)

    def f(r, k):
        v = math.sqrt(3) * jnp.abs(r)
        vs = jnp.where(v > 0, v, 1.0)

        def integrand(t):
            n = jnp.exp(-0.5 * t * t) / math.sqrt(2 * math.pi)
            return n * jnp.where(v > 0, M(vs, k * t) / vs, jax.scipy.special.erf(k * t / SQ2))

        val = quadax.quadgk(
            integrand, jnp.array([0.0, jnp.inf]), epsabs=0.0, epsrel=1e-12, max_ninter=100
        )[0]
        return 2 / 7 * val

    idx = np.linspace(0, R.size - 1, n_sub).astype(int)
    fj = jax.jit(jax.vmap(f))
    r, k = jnp.asarray(R[idx]), jnp.asarray(K[idx])
    t0 = time.perf_counter()
    c = fj.lower(r, k).compile()
    compile_s = time.perf_counter() - t0
    got = np.asarray(c(r, k))
    err = float(np.nanmax(np.abs(got / ref[idx] - 1)))
    t = median_time(lambda: c(r, k), repeats)
    return {
        "method": f"quadax.quadgk (JAX, {n_sub} pts)",
        "max_rel_err": err,
        "values_per_s": n_sub / t,
        "compile_s": compile_s,
    }


def plain_gh_row(R, K, ref, pts, repeats, n=32):
    """Gauss-Hermite on the even extension: int_0^inf N f = (1/2) int_R N(t) f(|t|) dt."""
    x, w = np.polynomial.hermite_e.hermegauss(n)
    x, w = jnp.asarray(x), jnp.asarray(w / math.sqrt(2 * math.pi))
    P = lambda z: 0.5 * erfc(-z / SQ2)  # noqa: E731
    Nf = lambda z: jnp.exp(-0.5 * z * z) / math.sqrt(2 * math.pi)  # noqa: E731

    def f(r, k):
        v = math.sqrt(3) * jnp.abs(r)[..., None]
        vs = jnp.where(v > 0, v, 1.0)
        a = k[..., None] * jnp.abs(x)
        M = -a + (vs + a) * P(vs + a) + Nf(vs + a) - (vs - a) * P(vs - a) - Nf(vs - a)
        m = jnp.where(v > 0, M / vs, jax.scipy.special.erf(a / SQ2))
        return 2 / 7 * 0.5 * jnp.sum(w * m, axis=-1)

    row = jax_row(
        f"plain Gauss-Hermite, even extension, n={n} (baseline)",
        f,
        R,
        K,
        ref,
        pts,
        repeats,
        grads=False,
    )
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes (< 1 min)")
    ap.add_argument("--points", type=int, default=None, help="points for throughput (1e6)")
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--png", type=Path, default=None)
    args = ap.parse_args(argv)
    quick = args.quick
    n_pts = args.points or (20_000 if quick else 1_000_000)
    repeats = args.repeats or (3 if quick else 5)
    rng = np.random.default_rng(0)
    pts = (rng.uniform(0, 10, n_pts), 10 ** rng.uniform(-1, 1, n_pts))
    R, K = error_set()
    ref = np.asarray(phi_prime_exact(jnp.asarray(R), jnp.asarray(K)))
    rows = []
    add = lambda row: (rows.append(row), print(_fmt(row), flush=True))  # noqa: E731
    print(_header())
    add(jax_row("jaxbc exact (closed form)", phi_prime_exact, R, K, ref, pts, repeats))
    sizes = (20, 24) if quick else (12, 16, 20, 24, 28, 32)
    for n in sizes:
        f = lambda r, k, n=n: phi_prime_quadrature(r, k, nodes=n)  # noqa: E731
        add(jax_row(f"quadrature rigid planar n={n}", f, R, K, ref, pts, repeats))
    add(
        jax_row(
            "quadrature rigid planar n=24 float32",
            phi_prime_quadrature,
            R,
            K,
            ref,
            pts,
            repeats,
            dtype=jnp.float32,
        )
    )
    fit = lambda r, k: jaxbc.effective_specularity(r, k, method="fit")  # noqa: E731
    valid = K <= 10  # Eq. 44 is a fit over 0 < k < 10
    add(
        jax_row(
            "Eq. 43 fit (method='fit'), error over k <= 10",
            fit,
            R[valid],
            K[valid],
            ref[valid],
            pts,
            repeats,
        )
    )
    add(owens_t_row(R, K, ref, pts, repeats))
    add(plain_gh_row(R, K, ref, pts, repeats))
    try:
        import quadax  # noqa: F401  (optional peer: pip install -e ".[bench]")
    except ImportError:
        print(
            "quadax not installed (pip install -e '.[bench]'): its row is left out", file=sys.stderr
        )
    else:
        add(quadax_row(R, K, ref, 20 if quick else 400, repeats))
    add(scipy_quad_row(R, K, ref, 10 if quick else 200))
    m = min(n_pts, 20_000)  # full kinematics is ~100x slower: fewer points for its rows
    law_pts = (pts[0][:m], pts[1][:m])
    for law, kin in (("wu", "planar"), ("rigid", "full"), ("wu", "full")):
        r, k, lref = law_set(law, kin)
        for n in (24,) if quick else (16, 20, 24, 32):
            f = lambda a, b, n=n, law=law, kin=kin: phi_prime_quadrature(  # noqa: E731
                a, b, law=law, kinematics=kin, nodes=n
            )
            add(
                jax_row(
                    f"quadrature {law} {kin} n={n}",
                    f,
                    r,
                    k,
                    lref,
                    law_pts,
                    repeats,
                    grads=not quick,
                )
            )
    # ratios measured in this run
    q = next(x for x in rows if x["method"] == "quadrature rigid planar n=24")
    qa = next((x for x in rows if x["method"].startswith("quadax")), None)
    summary = {
        "default_nodes": 24,
        "rigid_planar_default_values_per_s": q["values_per_s"],
        "ratio_vs_quadax": q["values_per_s"] / qa["values_per_s"] if qa else None,
        "quadax_max_rel_err": qa["max_rel_err"] if qa else None,
        "quadrature_max_rel_err": q["max_rel_err"],
        "devices": str(jax.devices()),
        "points": n_pts,
        "repeats": repeats,
    }
    print(json.dumps(summary, indent=1))
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "summary": summary}, indent=1) + "\n")
    if args.png:
        _plot(rows, args.png)
    return rows, summary


def _header():
    cols = f"{'max rel err':>11s} {'values/s':>11s} {'val+grad/s':>11s} {'compile s':>9s}"
    return f"{'method':58s} {cols}"


def _fmt(row):
    vg = row.get("values_grads_per_s")
    vg = f"{vg:11.3g}" if vg else f"{'-':>11s}"
    return (
        f"{row['method']:58s} {row['max_rel_err']:11.2e} {row['values_per_s']:11.3g} {vg} "
        f"{row['compile_s']:9.2f}"
    )


def _plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5))
    for row in rows:
        e = max(row["max_rel_err"], 1e-17) if np.isfinite(row["max_rel_err"]) else 1.0
        ax.scatter(row["values_per_s"], e)
        ax.annotate(row["method"], (row["values_per_s"], e), fontsize=6)
    ax.set(
        xscale="log",
        yscale="log",
        xlabel="values per second",
        ylabel="max relative error",
        title="phi'(r, k): speed versus error",
    )
    fig.tight_layout()
    fig.savefig(path, dpi=150)


if __name__ == "__main__":
    main()
