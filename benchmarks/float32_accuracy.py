"""Float32 accuracy of every method of ``effective_specularity`` on a dense (r, k) grid.

For each method x law x kinematics the library supports, the same method is evaluated with
float32 and with float64 inputs (the library follows the input dtype), and the maximum relative
differences are reported, each with the (r, k) where it occurs:

* ``f32/f64``: float32 against float64 of the same method (rounding of the float32 path);
* ``f32/ref`` and ``f64/ref``: against the reference, the exact closed form in float64 for the
  rigid body with the planar step (``method="exact"``), float64 quadrature otherwise (it is
  checked against mpmath by ``tests/test_quadrature.py``);
* ``d/dr``, ``d/dk``: the same for the partial derivatives by ``jax.grad``, float32 against
  float64, relative (``rel``) and in units of ``phi/r`` (resp. ``phi/k``): the error of the
  elasticity ``d ln phi/d ln r``, which stays meaningful where the partial vanishes (``d/dr``
  ~ ``r`` as ``r -> 0``); the JSON also has them against the reference.

Grids: ``r in {0} U geomspace(1e-4, 1e3, NR)``, ``k in geomspace(k_min, k_max, NK)`` with the
method's own range (``fit``: ``k <= 10``; ``series``: ``k < 1``). Per point, the Wu et al.
planar quadrature costs ~15x and the full kinematics ~200x the rigid planar one, so they use
coarser grids (``NR_WU x NK_WU``, ``NR_FULL x NK_FULL``).

Relative differences are ``|a - b| / |b|``; where ``b == 0`` (``d/dr`` at ``r = 0``) the
difference ``|a - b|`` itself is used. A non-finite float32 value or derivative is reported
as ``inf``.

Usage: ``python benchmarks/float32_accuracy.py [--quick] [--json PATH]``. A full run takes
about 2 minutes on a 2-core CPU.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import jaxbc  # noqa: E402

NR, NK = 400, 300  # dense grid
NR_WU, NK_WU = 200, 150  # Wu et al. planar (~15x the rigid body's cost per point)
NR_FULL, NK_FULL = 40, 30  # full kinematics (~200x)
R_RANGE = (1e-4, 1e3)
K_MIN = 1e-4
CHUNK = 8192

#: (method, law, kinematics, k_min, k_max, grid: "dense", "wu" or "full")
CASES = (
    ("exact", "rigid", "planar", K_MIN, 1e3, "dense"),
    ("quadrature", "rigid", "planar", K_MIN, 1e3, "dense"),
    ("quadrature", "wu", "planar", K_MIN, 1e3, "wu"),
    ("quadrature", "rigid", "full", K_MIN, 1e3, "full"),
    ("quadrature", "wu", "full", K_MIN, 1e3, "full"),
    ("surrogate", "rigid", "planar", K_MIN, 1e3, "dense"),
    ("surrogate", "wu", "planar", K_MIN, 1e3, "wu"),
    ("fit", "rigid", "planar", K_MIN, 10.0, "dense"),
    ("series", "rigid", "planar", K_MIN, 0.99, "dense"),
)


SIZES = {"dense": (NR, NK), "wu": (NR_WU, NK_WU), "full": (NR_FULL, NK_FULL)}
QUICK_SIZES = {"dense": (60, 40), "wu": (30, 20), "full": (12, 8)}


def grid(k_min, k_max, nr, nk):
    """Flattened (r, k) arrays of the product grid (float64 holding float32 values)."""
    r = np.concatenate([[0.0], np.geomspace(*R_RANGE, nr)])
    k = np.geomspace(k_min, k_max, nk)
    R, K = np.meshgrid(r, k, indexing="ij")
    # float32-representable points: both paths see the same inputs, so the differences are
    # the float32 computation's own rounding, not the rounding of r and k times the
    # condition number
    return (
        R.ravel().astype(np.float32).astype(np.float64),
        K.ravel().astype(np.float32).astype(np.float64),
    )


def _functions(method, law, kinematics):
    def f(r, k):
        return jaxbc.effective_specularity(r, k, law=law, kinematics=kinematics, method=method)

    def value_and_grads(r, k):
        phi = f(r, k)
        dr, dk = jax.grad(lambda a, b: jnp.sum(f(a, b)), argnums=(0, 1))(r, k)
        return phi, dr, dk

    return jax.jit(f), jax.jit(value_and_grads)


def evaluate(method, law, kinematics, r, k, dtype, grads=True):
    """``(phi, d/dr, d/dk)`` as float64 NumPy arrays (``None`` for the partials if not
    ``grads``), computed in ``dtype`` in chunks of ``CHUNK`` points (one compilation)."""
    f, fg = _functions(method, law, kinematics)
    n = r.size
    m = -(-n // CHUNK) * CHUNK
    rp = np.pad(r, (0, m - n), constant_values=1.0).astype(dtype)
    kp = np.pad(k, (0, m - n), constant_values=1.0).astype(dtype)
    outs = []
    for i in range(0, m, CHUNK):
        a, b = jnp.asarray(rp[i : i + CHUNK]), jnp.asarray(kp[i : i + CHUNK])
        o = fg(a, b) if grads else (f(a, b),)
        outs.append([np.asarray(x, np.float64) for x in o])
    res = [np.concatenate(c)[:n] for c in zip(*outs, strict=True)]
    return tuple(res) if grads else (res[0], None, None)


def rel_diff(a, b):
    """Elementwise ``|a - b| / |b|`` (``|a - b|`` where ``b == 0``; ``inf`` where ``a`` is not
    finite)."""
    d = np.abs(a - b)
    out = np.where(b != 0, d / np.where(b != 0, np.abs(b), 1.0), d)
    return np.where(np.isfinite(a), out, np.inf)


def worst(a, b, r, k):
    """``{"max": ..., "r": ..., "k": ...}`` for the largest ``rel_diff(a, b)``."""
    e = rel_diff(a, b)
    i = int(np.argmax(e))
    return {"max": float(e[i]), "r": float(r[i]), "k": float(k[i])}


def worst_scaled(a, b, x, phi, r, k):
    """Largest ``|a - b| |x| / |phi|``: the error of a partial ``d phi/dx`` in units of
    ``phi/x``, i.e. the absolute error of the elasticity ``d ln phi / d ln x`` (well defined
    where the partial itself vanishes, e.g. ``d/dr`` at ``r -> 0``)."""
    e = np.abs(a - b) * np.abs(x) / np.abs(phi)
    e = np.where(np.isfinite(a), e, np.inf)
    i = int(np.argmax(e))
    return {"max": float(e[i]), "r": float(r[i]), "k": float(k[i])}


def measure(cases=CASES, sizes=None, verbose=False):
    """One record per case: grid, timings and the worst relative differences (module doc).

    ``sizes`` maps the grid names of ``CASES`` to ``(nr, nk)``; default :data:`SIZES`."""
    sizes = SIZES if sizes is None else sizes
    records = []
    ref_cache = {}
    for method, law, kin, k_min, k_max, size in cases:
        t0 = time.perf_counter()
        shape = sizes[size]
        r, k = grid(k_min, k_max, *shape)
        p32, r32, k32 = evaluate(method, law, kin, r, k, np.float32)
        p64, r64, k64 = evaluate(method, law, kin, r, k, np.float64)
        ref_method = "exact" if (law, kin) == ("rigid", "planar") else "quadrature"
        key = (ref_method, law, kin, k_min, k_max, shape)
        if key not in ref_cache:
            if ref_method == method:
                ref_cache[key] = (p64, r64, k64)
            else:
                ref_cache[key] = evaluate(ref_method, law, kin, r, k, np.float64)
        pref, rref, kref = ref_cache[key]
        rec = {
            "method": method,
            "law": law,
            "kinematics": kin,
            "reference": f"{ref_method} float64",
            "grid": {
                "r": [0.0, *R_RANGE],
                "nr": shape[0] + 1,
                "k": [k_min, k_max],
                "nk": shape[1],
            },
            "finite_float32": bool(
                np.all(np.isfinite(p32)) and np.all(np.isfinite(r32)) and np.all(np.isfinite(k32))
            ),
            "value_f32_vs_f64": worst(p32, p64, r, k),
            "value_f32_vs_ref": worst(p32, pref, r, k),
            "value_f64_vs_ref": worst(p64, pref, r, k),
            "ddr_f32_vs_f64": worst(r32, r64, r, k),
            "ddk_f32_vs_f64": worst(k32, k64, r, k),
            "ddr_f32_vs_ref": worst(r32, rref, r, k),
            "ddk_f32_vs_ref": worst(k32, kref, r, k),
            "ddr_f32_vs_f64_scaled": worst_scaled(r32, r64, r, p64, r, k),
            "ddk_f32_vs_f64_scaled": worst_scaled(k32, k64, k, p64, r, k),
            "seconds": round(time.perf_counter() - t0, 1),
        }
        records.append(rec)
        if verbose:
            print(_row(rec), flush=True)
    return records


def _fmt(w):
    return f"{w['max']:.1e} ({w['r']:.3g}, {w['k']:.3g})"


HEADER = (
    "| method | law | kin. | grid | value f32/f64 (r, k) | value f32/ref | value f64/ref "
    "| d/dr f32/f64: rel; in phi/r | d/dk f32/f64: rel; in phi/k | finite | s |"
)


def _row(rec):
    g = rec["grid"]
    return (
        f"| {rec['method']} | {rec['law']} | {rec['kinematics']} | {g['nr']}x{g['nk']}, "
        f"k {g['k'][0]:g}-{g['k'][1]:g} | {_fmt(rec['value_f32_vs_f64'])} "
        f"| {_fmt(rec['value_f32_vs_ref'])} | {_fmt(rec['value_f64_vs_ref'])} "
        f"| {_fmt(rec['ddr_f32_vs_f64'])}; {_fmt(rec['ddr_f32_vs_f64_scaled'])} "
        f"| {_fmt(rec['ddk_f32_vs_f64'])}; {_fmt(rec['ddk_f32_vs_f64_scaled'])} "
        f"| {'yes' if rec['finite_float32'] else 'NO'} | {rec['seconds']} |"
    )


def table(records):
    """Markdown table of ``measure``'s records."""
    sep = "|" + "---|" * HEADER.count(" | ") + "---|"
    return "\n".join([HEADER, sep, *(_row(r) for r in records)])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="coarse grids (smoke test)")
    p.add_argument("--json", metavar="PATH", help="also write the records as JSON")
    p.add_argument("--method", action="append", help="only these methods (repeatable)")
    a = p.parse_args(argv)
    cases = [c for c in CASES if a.method is None or c[0] in a.method]
    sizes = QUICK_SIZES if a.quick else SIZES
    t0 = time.perf_counter()
    print(HEADER)
    print("|" + "---|" * HEADER.count(" | ") + "---|")
    records = measure(cases, sizes, verbose=True)
    print(f"\ntotal {time.perf_counter() - t0:.0f} s")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(records, fh, indent=1)
    return records


if __name__ == "__main__":
    main(sys.argv[1:])
