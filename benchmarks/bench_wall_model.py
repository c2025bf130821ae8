"""Wall models: build time, certified error and evaluation speed against the exact method.

For each (law, kinematics, rtol): pieces/terms, certified error, the first build in a fresh
process (compilation of the build and of the evaluator included, measured in a subprocess after
`import jaxbc` and one trivial JAX operation) and the median build of a new wall after it
(another `mu`, `k` from 0.02 to 1e4: no compilation), and on `--n` float64 points `r` uniform
in [0, `--rmax`] (default 1e6, as in the README's table) the throughput of the model's value
and of value + d/dr, with the exact method (jaxbc, rigid body, planar) and NumPy +
`scipy.special.owens_t` on the closed form measured in the same run as baselines (their
errors against the exact method are printed too). Medians of `--repeats`.

First, the floor case: rigid planar at `rtol = 1e-13` on `--n` points uniform in [1e-3, 10]
(what a solver's walls see): the same ratios, the model's elementwise operations per point
(counted in the compiled HLO, load-independent) and the fraction of this CPU's measured peak
(benchmarks/peak.py: a matrix product's FLOP/s, STREAM triad) the value reaches, in float64
and float32 (the same model evaluated at float32 points).

`--calibrate` instead prints the largest certified error over `k` in [0, 1e4] of each size of
`SIZES` for every law and kinematics, the data behind `jaxbc._src.methods.wall_model.SIZES`.

Usage: python benchmarks/bench_wall_model.py [--n 1000000] [--rmax 1e6] [--repeats 7]
    [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import time

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import peak  # noqa: E402  (benchmarks/peak.py, beside this script)

from jaxbc import wall_model  # noqa: E402
from jaxbc._src.methods import wall_model as wm  # noqa: E402
from jaxbc.apps.bench import median_time, phi_numpy  # noqa: E402  (shared timers)
from jaxbc.collision import RigidBody, WuEtAl  # noqa: E402
from jaxbc.exact import phi_prime_exact  # noqa: E402

CASES = (
    ("rigid", "planar", 1e-10),
    ("rigid", "planar", 1e-13),
    ("wu", "planar", 1e-10),
    ("rigid", "full", 1e-10),
    ("wu", "full", 1e-10),
)
MU, E = 0.3, 0.9  # k = 1.995


def make_law(name, mu=MU, e=E):
    return (RigidBody if name == "rigid" else WuEtAl)(mu, e)


_FIRST = """
import json, sys, time
import jax
jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp
jax.block_until_ready(jnp.ones(3) + 1)  # JAX's own start-up, not the wall model's
import jaxbc
law = getattr(jaxbc, sys.argv[1])(0.3, 0.9)
r = jnp.linspace(0.0, 10.0, 1237)  # a shape no certification grid has (it would be compiled)
t0 = time.perf_counter()
m = jaxbc.wall_model(law, kinematics=sys.argv[2], rtol=float(sys.argv[3]))
jax.block_until_ready(m.coef)
t1 = time.perf_counter()
jax.block_until_ready(m(r))
t2 = time.perf_counter()
print(json.dumps({"build": t1 - t0, "first_call": t2 - t1}))
"""


def first_build(name, kin, rtol):
    """Seconds of the first build in a fresh process, and of the model's first call."""
    import subprocess
    import sys

    cls = "RigidBody" if name == "rigid" else "WuEtAl"
    out = subprocess.run(
        [sys.executable, "-c", _FIRST, cls, kin, repr(rtol)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    d = json.loads(out.strip().splitlines()[-1])
    return d["build"], d["first_call"]


def build_times(name, kin, rtol, repeats):
    """(model, first build s, first call s, median s of a new wall's build after the first)."""
    first, first_call = first_build(name, kin, rtol)
    model = jax.block_until_ready(wall_model(make_law(name), kinematics=kin, rtol=rtol))
    # a new wall each time (another mu, k from 0.02 to 1e4): what an inverse problem or a new
    # wall costs once the process has built one
    mus = np.geomspace(0.003, 1500.0, max(repeats, 3))
    ts = []
    for mu in mus:
        lw = make_law(name, float(mu), 0.9)
        t0 = time.perf_counter()
        jax.block_until_ready(wall_model(lw, kinematics=kin, rtol=rtol).coef)
        ts.append(time.perf_counter() - t0)
    return model, first, first_call, float(np.median(ts))


def calibrate():
    ks = (0.0, 1e-8, 0.01, 0.1, 0.3, 1.0, 2.0, 4.0, 10.0, 30.0, 100.0, 300.0, 1e3, 3e3, 1e4)
    print(
        "largest certified error over k in [0, 1e4] (k = " + ", ".join(f"{k:g}" for k in ks) + ")"
    )
    for name in ("rigid", "wu"):
        for kin in ("planar", "full"):
            for lim, pieces, n in wm.SIZES:
                errs = []
                for k in ks:
                    law = make_law(name, k / 6.65, 0.9)
                    c, _, a, s, rc, ref = wm._build(law, kin, pieces, n, True)
                    errs.append(float(wm._certify(c, a, s, rc, ref, pieces)))
                worst = int(np.argmax(errs))
                print(
                    f"{name:5s} {kin:6s} rtol >= {lim:7.0e}: {pieces} x {n}: max {errs[worst]:.2e}"
                    f" (k = {ks[worst]:g})",
                    flush=True,
                )


def floor_case(n, repeats):
    """Rigid planar, rtol 1e-13, `n` points uniform in [1e-3, 10]: ratios against the exact
    method and NumPy + owens_t, value + d/dr and jvp over the value, operations per point and
    the fraction of the measured peak, float64 and float32."""
    rng = np.random.default_rng(1)
    r = rng.uniform(1e-3, 10.0, n)
    k = 3.5 * MU * (1 + E)
    model = wall_model(make_law("rigid"), rtol=1e-13)
    rj, kj = jnp.asarray(r), jnp.full(n, k)
    exact = jax.jit(phi_prime_exact)
    val = jax.jit(model.__call__)
    vd = jax.jit(model.value_and_derivative)
    jvp = jax.jit(lambda x: jax.jvp(model, (x,), (jnp.ones_like(x),)))
    grad = jax.jit(jax.vmap(jax.grad(model)))
    for f in (val, vd, jvp, grad):
        jax.block_until_ready(f(rj))
    jax.block_until_ready(exact(rj, kj))
    t_exact = median_time(lambda: exact(rj, kj), repeats)
    t_np = median_time(lambda: phi_numpy(r, np.full(n, k)), max(3, repeats // 2))
    t_val = median_time(lambda: val(rj), repeats)
    t_vd = median_time(lambda: vd(rj), repeats)
    t_jvp = median_time(lambda: jvp(rj), repeats)
    t_grad = median_time(lambda: grad(rj), repeats)
    err = float(np.max(np.abs(np.asarray(val(rj)) / np.asarray(exact(rj, kj)) - 1)))
    out = {
        "P x N": f"{model.pieces}+1x{model.terms}",
        "exact_s": t_exact,
        "numpy_owens_t_s": t_np,
        "value_s": t_val,
        "x_exact": t_exact / t_val,
        "x_owens_t": t_np / t_val,
        "value_and_derivative_ratio": t_val / t_vd,
        "jvp_ratio": t_val / t_jvp,
        "grad_ratio": t_val / t_grad,
        "err_vs_exact": err,
        "certified": float(model.max_rel_error),
    }
    print(
        f"floor: rigid planar rtol 1e-13 ({out['P x N']}), {n:,} points r in [1e-3, 10]: "
        f"value {t_val * 1e3:.2f} ms = {out['x_exact']:.1f}x exact ({t_exact * 1e3:.0f} ms), "
        f"{out['x_owens_t']:.1f}x numpy+owens_t ({t_np * 1e3:.0f} ms); value+d/dr "
        f"{out['value_and_derivative_ratio']:.2f}, jvp {out['jvp_ratio']:.2f}, grad "
        f"{out['grad_ratio']:.2f} of the value's throughput; err vs exact {err:.1e} "
        f"(certified {out['certified']:.1e})",
        flush=True,
    )
    for dt in (jnp.float64, jnp.float32):
        x = rj.astype(dt)
        f = jax.jit(model.__call__)
        jax.block_until_ready(f(x))
        t = median_time(lambda f=f, x=x: f(x), repeats)
        ops = peak.ops_per_point(model.__call__, x)
        fma = peak.fma_peak(dt, repeats)
        bw = peak.stream_triad(dt, repeats)
        size = jnp.dtype(dt).itemsize
        name = jnp.dtype(dt).name
        out[name] = {
            "value_s": t,
            "ops_per_point": ops,
            "peak_ops_per_s": fma,
            "stream_bytes_per_s": bw,
            "fraction_of_arithmetic_peak": ops * n / t / fma,
            "fraction_of_stream": 2 * size * n / t / bw,
        }
        print(
            f"  {name}: {t * 1e3:.2f} ms, {ops} ops/point -> {ops * n / t / 1e9:.2f} G ops/s, "
            f"{out[name]['fraction_of_arithmetic_peak']:.2f} of the matrix product's "
            f"{fma / 1e9:.1f} GFLOP/s; {2 * size * n / t / 1e9:.2f} GB/s moved, "
            f"{out[name]['fraction_of_stream']:.2f} of STREAM triad ({bw / 1e9:.1f} GB/s)",
            flush=True,
        )
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=10**6)
    p.add_argument("--rmax", type=float, default=1e6)
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--json", type=str, default=None)
    p.add_argument("--calibrate", action="store_true")
    p.add_argument("--floor-only", action="store_true", help="only the floor case")
    args = p.parse_args(argv)
    if args.calibrate:
        calibrate()
        return
    import os

    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs", flush=True)
    floor = floor_case(args.n, args.repeats)
    if args.floor_only:
        if args.json:
            with open(args.json, "w") as fh:
                json.dump({"floor": floor}, fh, indent=1)
        return

    rng = np.random.default_rng(0)
    r = rng.uniform(0.0, args.rmax, args.n)
    rj = jnp.asarray(r)
    k = 3.5 * MU * (1 + E)
    kj = jnp.full_like(rj, k)
    kn = np.full_like(r, k)

    exact = jax.jit(phi_prime_exact)
    ref = np.asarray(jax.block_until_ready(exact(rj, kj)))
    t_exact = median_time(lambda: exact(rj, kj), args.repeats)
    t_np = median_time(lambda: phi_numpy(r, kn), max(3, args.repeats // 2))
    err_np = float(np.max(np.abs(phi_numpy(r, kn) / ref - 1)))
    print(
        f"{args.n:,} float64 points, r in [0, {args.rmax:g}], mu = {MU}, e = {E} (k = {k:g}); "
        f"median of {args.repeats}"
    )
    print(
        f"baselines: exact {args.n / t_exact / 1e6:.2f} Mpoints/s; numpy+owens_t "
        f"{args.n / t_np / 1e6:.2f} Mpoints/s (max rel err vs exact {err_np:.1e})"
    )
    hdr = (
        f"{'law':5s} {'kin':6s} {'rtol':>6s} {'P x N':>6s} {'certified':>9s} {'err/exact':>9s} "
        f"{'1st build':>9s} {'1st call':>8s} {'build':>8s} {'Mpts/s':>7s} {'x exact':>7s} "
        f"{'x owens':>7s} {'v+d/dr':>6s} {'jvp':>5s}"
    )
    print(hdr)
    rows = []
    for name, kin, rtol in CASES:
        model, first, first_call, t_build = build_times(name, kin, rtol, args.repeats)
        val = jax.jit(model.__call__)
        vd = jax.jit(model.value_and_derivative)
        jvp = jax.jit(lambda x, m=model: jax.jvp(m, (x,), (jnp.ones_like(x),)))
        got = np.asarray(jax.block_until_ready(val(rj)))
        jax.block_until_ready(vd(rj))
        jax.block_until_ready(jvp(rj))
        t_val = median_time(lambda f=val: f(rj), args.repeats)
        t_vd = median_time(lambda f=vd: f(rj), args.repeats)
        t_jvp = median_time(lambda f=jvp: f(rj), args.repeats)
        err = float(np.max(np.abs(got / ref - 1))) if (name, kin) == ("rigid", "planar") else None
        row = {
            "law": name,
            "kinematics": kin,
            "rtol": rtol,
            "pieces": model.pieces,
            "terms": model.terms,
            "certified": float(model.max_rel_error),
            "err_vs_exact": err,
            "first_build_s": first,
            "first_call_s": first_call,
            "build_s": t_build,
            "values_per_s": args.n / t_val,
            "x_exact": t_exact / t_val,
            "x_owens_t": t_np / t_val,
            "value_and_derivative_ratio": t_val / t_vd,
            "jvp_ratio": t_val / t_jvp,
        }
        rows.append(row)
        e_s = f"{err:9.1e}" if err is not None else f"{'-':>9s}"
        print(
            f"{name:5s} {kin:6s} {rtol:6.0e} {model.pieces:>2d}+1x{model.terms:<3d} "
            f"{row['certified']:9.1e} {e_s} {first:8.2f}s {first_call:7.2f}s "
            f"{t_build * 1e3:6.1f}ms "
            f"{args.n / t_val / 1e6:7.1f} {row['x_exact']:7.1f} {row['x_owens_t']:7.1f} "
            f"{row['value_and_derivative_ratio']:6.2f} {row['jvp_ratio']:5.2f}",
            flush=True,
        )
    print("P+1 x N: pieces of [0, R_T] + tail x terms; 1st build / 1st call: in a fresh process")
    print("(compilation included); build: a new wall each time after the first (k 0.02-1e4);")
    print("v+d/dr, jvp: throughput of value+derivative (one pass / jax.jvp) over the value's.")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(
                {
                    "n": args.n,
                    "rmax": args.rmax,
                    "exact_s": t_exact,
                    "numpy_owens_t_s": t_np,
                    "floor": floor,
                    "rows": rows,
                },
                fh,
                indent=1,
            )


if __name__ == "__main__":
    main()
