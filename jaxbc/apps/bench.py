"""Speed versus error of the ways to compute phi'(r, k) (Eq. 39-44, docs/model.md).

One row per method and node count: the maximum relative error over a fixed (r, k) set (against
the exact closed form for the rigid body with the planar step, itself 4.4e-16 from mpmath;
against the mpmath tables otherwise: `law_reference.json`, and `rigid_planar_reference.json`
for the exact closed form's own row), the throughput of values and of values with gradients
(d/dr, d/dk) on `--points` random points, and the compile time. Throughputs are medians of
`--repeats` runs, all measured in the same process, so ratios between rows are meaningful.

Peers: scipy.integrate.quad per point (on a subset), the NumPy/SciPy closed form with
scipy.special.owens_t, quadax adaptive Gauss-Kronrod in JAX on the same integrand (on a subset;
not with `--quick`: its compile alone takes ~15 s), Eq. 43 (method="fit"), and plain
Gauss-Hermite on the even extension (a baseline, not shipped). A peer that is not installed
(scipy, quadax: `pip install 'jaxbc[bench]'`) is left out with a note; the notes follow the
table (and scipy's `IntegrationWarning`s are counted there, not printed). With its defaults it
runs about 11 minutes on a 2-core CPU, `--quick` well under one.

Usage: `python -m jaxbc bench [--quick] [--json] [--json-file PATH] [--png PATH] [--quiet]`
(`benchmarks/speed_vs_error.py` is the same with the same options).
"""

from __future__ import annotations

import json
import math
import sys
import time
import warnings
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from jax.scipy.special import erfc

import jaxbc
from jaxbc.exact import phi_prime_exact
from jaxbc.quadrature import phi_prime_quadrature

__all__ = ["error_set", "jax_row", "law_reference_path", "law_set", "run"]

REFERENCE_NAME = "law_reference.json"
RIGID_REFERENCE_NAME = "rigid_planar_reference.json"
SQ2 = math.sqrt(2.0)
#: the quick sizes: `--quick` finishes in well under a minute on a 2-core CPU
#: (default nodes only, gradients on the default row only, no quadax row)
QUICK = {"points": 5_000, "law_points": 500, "repeats": 3, "scipy_points": 10}
FULL = {"points": 1_000_000, "law_points": 20_000, "repeats": 5, "scipy_points": 200}


def error_set():
    """The fixed (r, k) set for the rigid planar rows: r in [0, 1000], k in [1e-3, 1000]."""
    r = np.concatenate([[0.0, 1e-6, 1e-3], np.logspace(-2, 3, 30)])
    k = np.logspace(-3, 3, 25)
    R, K = (a.ravel() for a in np.meshgrid(r, k))
    return R, K


def law_reference_path():
    """The shipped mpmath table of the Wu law and the full kinematics.

    `jaxbc/data/law_reference.json`, made by `scripts/make_law_reference.py`.
    """
    return Path(jaxbc.__file__).resolve().parent / "data" / REFERENCE_NAME


def law_set(law, kin):
    """`(r, k, phi')` of the shipped mpmath table for `(law, kin)`."""
    d = json.loads(law_reference_path().read_text())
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
    """docs/model.md's closed form in vectorised NumPy with `scipy.special.owens_t` (a peer)."""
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


#: The wall of the wall-model rows: mu = 0.3, e_w = 0.9 (k = 1.995).
WALL = (0.3, 0.9)


def wall_model_cases(quick):
    """`(law, kinematics, rtol)` of the wall-model rows."""
    if quick:
        return [("rigid", "planar", 1e-10)]
    return [
        (law, kin, tol)
        for law in ("rigid", "wu")
        for kin in ("planar", "full")
        for tol in ((1e-6, 1e-10, 1e-13) if (law, kin) == ("rigid", "planar") else (1e-6, 1e-10))
    ]


def wall_model_row(law_name, kin, tol, pts, repeats, grads):
    """The row of one wall model (:func:`jaxbc.wall_model`) of the wall :data:`WALL`.

    The error is over `r` in `{0} U [1e-4, 1e6]` against the accurate method at that wall
    (exact for rigid/planar, 32-node quadrature otherwise); the throughput on the random `r`
    of `pts`. The row's name gives the pieces x terms and the certified error.
    """
    from jaxbc import RigidBody, WuEtAl
    from jaxbc.methods import Exact, Quadrature

    r_check = np.concatenate([[0.0], np.geomspace(1e-4, 1e6, 400)])
    law = {"rigid": RigidBody, "wu": WuEtAl}[law_name](*WALL)
    accurate = Exact() if (law_name, kin) == ("rigid", "planar") else Quadrature(nodes=32)
    ref = np.asarray(
        jaxbc.effective_specularity(jnp.asarray(r_check), law=law, kinematics=kin, method=accurate)
    )
    t0 = time.perf_counter()
    model = jaxbc.wall_model(law, kinematics=kin, rtol=tol)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    jax.block_until_ready(jaxbc.wall_model(law, kinematics=kin, rtol=tol).coef)
    build = time.perf_counter() - t0
    name = (
        f"wall model {law_name} {kin} rtol={tol:g} ({model.pieces}+1x{model.terms}, "
        f"certified {float(model.max_rel_error):.1e})"
    )
    k = np.full_like(r_check, float(law.k))
    row = jax_row(name, lambda a, b, m=model: m(a), r_check, k, ref, pts, repeats, grads)
    row["build_s"] = build
    row["first_build_s"] = first
    return row


def _missing(name):
    """True (and the module is not imported) when the optional peer `name` is unavailable."""
    import importlib

    try:
        importlib.import_module(name)
    except ImportError:
        return True
    return False


def rigid_reference_set():
    """`(r, k, phi')` of the shipped 40-digit mpmath table of the rigid body, planar step
    (`jaxbc/data/rigid_planar_reference.json`, 182 points): the exact row's reference."""
    d = json.loads((law_reference_path().parent / RIGID_REFERENCE_NAME).read_text())
    f = lambda key: np.array([float(x[key]) for x in d["rows"]])  # noqa: E731
    return f("r"), f("k"), f("phi")


def _scipy_quad_row_quietly(R, K, ref, n_sub):
    """:func:`scipy_quad_row` with its `IntegrationWarning`s counted, not printed: the row's
    error is measured all the same; returns `(row, warned)`."""
    from scipy.integrate import IntegrationWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", IntegrationWarning)
        row = scipy_quad_row(R, K, ref, n_sub)
    return row, sum(issubclass(w.category, IntegrationWarning) for w in caught)


def plan(quick=False, points=None, repeats=None):
    """The rows :func:`run` measures, in order: `(tasks, notes)`, each task `(name, make)` with
    `make()` returning one row; `notes` say what is left out and why."""
    sizes = QUICK if quick else FULL
    n_pts = points or sizes["points"]
    repeats = repeats or sizes["repeats"]
    rng = np.random.default_rng(0)
    pts = (rng.uniform(0, 10, n_pts), 10 ** rng.uniform(-1, 1, n_pts))
    R, K = error_set()
    ref = np.asarray(phi_prime_exact(jnp.asarray(R), jnp.asarray(K)))
    tasks, notes = [], []
    grads = not quick

    def task(name, make):
        tasks.append((name, make))

    Rm, Km, refm = rigid_reference_set()
    exact = "jaxbc exact (closed form), error vs mpmath"
    task(exact, lambda: jax_row(exact, phi_prime_exact, Rm, Km, refm, pts, repeats, grads))
    for n in (24,) if quick else (12, 16, 20, 24, 28, 32):
        f = lambda r, k, n=n: phi_prime_quadrature(r, k, nodes=n)  # noqa: E731
        name = f"quadrature rigid planar n={n}"
        task(name, lambda name=name, f=f: jax_row(name, f, R, K, ref, pts, repeats))
    f32 = "quadrature rigid planar n=24 float32"
    task(
        f32,
        lambda: jax_row(
            f32, phi_prime_quadrature, R, K, ref, pts, repeats, grads, dtype=jnp.float32
        ),
    )
    fit = lambda r, k: jaxbc.effective_specularity(r, k, method="fit")  # noqa: E731
    valid = K <= 10  # Eq. 44 is a fit over 0 < k < 10
    fit_name = "Eq. 43 fit (method='fit'), error over k <= 10"
    task(
        fit_name,
        lambda: jax_row(fit_name, fit, R[valid], K[valid], ref[valid], pts, repeats, grads),
    )
    sur = lambda r, k: jaxbc.effective_specularity(r, k, method="surrogate")  # noqa: E731
    sur_name = "surrogate (method='surrogate')"
    task(sur_name, lambda: jax_row(sur_name, sur, R, K, ref, pts, repeats, grads))
    scipy_missing = _missing("scipy")
    if scipy_missing:
        notes.append("scipy not installed (pip install 'jaxbc[bench]'): its rows are left out")
    else:
        task("NumPy/SciPy closed form (owens_t)", lambda: owens_t_row(R, K, ref, pts, repeats))
    task("plain Gauss-Hermite (baseline)", lambda: plain_gh_row(R, K, ref, pts, repeats))
    if quick:
        notes.append("quadax row left out with --quick (its compile alone takes ~15 s)")
    elif _missing("quadax"):
        notes.append("quadax not installed (pip install 'jaxbc[bench]'): its row is left out")
    else:
        task("quadax.quadgk (JAX)", lambda: quadax_row(R, K, ref, 400, repeats))
    if not scipy_missing:

        def quad():
            row, warned = _scipy_quad_row_quietly(R, K, ref, sizes["scipy_points"])
            if warned:
                notes.append(
                    f"scipy.integrate.quad issued {warned} IntegrationWarning(s) (epsrel=1e-13 "
                    "not reached at some points); its row's error is measured all the same"
                )
            return row

        task("scipy.integrate.quad (per point)", quad)
    m = min(n_pts, sizes["law_points"])  # full kinematics is ~100x slower: fewer points
    law_pts = (pts[0][:m], pts[1][:m])
    for law, kin in (("wu", "planar"), ("rigid", "full"), ("wu", "full")):
        r, k, lref = law_set(law, kin)
        for n in (24,) if quick else (16, 20, 24, 32):
            f = lambda a, b, n=n, law=law, kin=kin: phi_prime_quadrature(  # noqa: E731
                a, b, law=law, kinematics=kin, nodes=n
            )
            name = f"quadrature {law} {kin} n={n}"
            task(
                name,
                lambda name=name, f=f, r=r, k=k, lref=lref: jax_row(
                    name, f, r, k, lref, law_pts, repeats, grads
                ),
            )
    for law, kin, tol in wall_model_cases(quick):
        task(
            f"wall model {law} {kin} rtol={tol:g}",
            lambda c=(law, kin, tol): wall_model_row(*c, pts, repeats, grads),
        )
    meta = {"points": n_pts, "repeats": repeats, "quick": bool(quick)}
    return tasks, notes, meta


def run(quick=False, points=None, repeats=None, progress=None, step=None):
    """Run the benchmark; return `{"rows": [...], "summary": {...}, "notes": [...]}`.

    `progress(text)` receives the header and each row as it is measured; `step(name, done,
    total)` is called before each row (a progress bar). The notes (what is left out, what a
    peer warned) are returned, not printed: they follow the table.
    """
    say = progress or (lambda text: None)
    tasks, notes, meta = plan(quick, points, repeats)
    rows = []
    say(_header())
    for i, (name, make) in enumerate(tasks):
        if step is not None:
            step(name, i, len(tasks))
        rows.append(make())
        say(_fmt(rows[-1]))
    if step is not None:
        step("done", len(tasks), len(tasks))
    q = next(x for x in rows if x["method"] == "quadrature rigid planar n=24")
    qa = next((x for x in rows if x["method"].startswith("quadax")), None)
    summary = {
        "default_nodes": 24,
        "rigid_planar_default_values_per_s": q["values_per_s"],
        "ratio_vs_quadax": q["values_per_s"] / qa["values_per_s"] if qa else None,
        "quadax_max_rel_err": qa["max_rel_err"] if qa else None,
        "quadrature_max_rel_err": q["max_rel_err"],
        "devices": str(jax.devices()),
        **meta,
    }
    return {"rows": rows, "summary": summary, "notes": notes}


def _strict(obj):
    """`obj` with non-finite floats as `None`: JSON has no NaN or infinity."""
    if isinstance(obj, dict):
        return {k: _strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_strict(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def execute(args, out=None):
    """Run with parsed, checked `args`; print the table (or JSON); return the exit status.

    The table goes to stdout (stderr with `--json`), each row as it is measured, then the
    notes and the summary; a progress bar on stderr (:func:`jaxbc.apps.arguments.progress_bar`).
    """
    from tqdm import tqdm

    from jaxbc.apps.arguments import progress_bar

    out = out or sys.stdout
    jax.config.update("jax_enable_x64", True)  # an application, not the library
    stream = sys.stderr if args.json else out
    table = not (args.json and args.quiet)  # on stderr with --json: progress, which --quiet stops
    bars = []  # the bar, made at the first row, when the number of rows is known

    def step(name, done, total):
        if not bars:
            bars.append(progress_bar(args.quiet, total=total, unit="row"))
        bars[0].update(done - bars[0].n)
        bars[0].set_description_str(name)

    def show(text):  # above the bar
        if table:
            tqdm.write(text, file=stream)
            stream.flush()

    try:
        result = run(
            quick=args.quick,
            points=args.points,
            repeats=args.repeats,
            progress=show,
            step=step,
        )
    finally:
        for bar in bars:
            bar.close()
    text = json.dumps(_strict(result), indent=1, allow_nan=False) + "\n"
    if args.json_file is not None:
        args.json_file.write_text(text)
    if args.png is not None:
        _plot(result["rows"], args.png)
    if table:  # the notes follow the table
        for note in result["notes"]:
            print(f"note: {note}", file=stream)
    if args.json:
        out.write(text)
    else:
        print("\nsummary", file=out)
        for key, value in result["summary"].items():
            shown = f"{value:.3g}" if isinstance(value, float) else value
            print(f"  {key.replace('_', ' ')}: {'-' if value is None else shown}", file=out)
    return 0


def _header():
    cols = f"{'max rel err':>11s} {'values/s':>11s} {'val+grad/s':>11s} {'compile s':>9s}"
    return f"{'method':64s} {cols}"


def _fmt(row):
    vg = row.get("values_grads_per_s")
    vg = f"{vg:11.3g}" if vg else f"{'-':>11s}"
    return (
        f"{row['method']:64s} {row['max_rel_err']:11.2e} {row['values_per_s']:11.3g} {vg} "
        f"{row['compile_s']:9.2f}"
    )


def _plot(rows, path):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 5), layout="constrained")  # no pyplot, no global state
    FigureCanvasAgg(fig)
    ax = fig.subplots()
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
    fig.savefig(path, dpi=150)
