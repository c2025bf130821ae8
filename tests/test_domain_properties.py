"""Property-based checks of every row of docs/domain.md, on generated hard and bad inputs.

Each hypothesis example draws arrays of `N` values (edge values mixed with log-uniform floats
over the whole range of the dtype) and evaluates them in one vectorised call, compiled once per
function, dtype and mode (eager, `jit`, `vmap`, `grad`). References are limits derived on paper
(tests/domain_cases.py), SciPy's Owen's T, mpmath, or another method within the stated errors
(README.md's methods table, docs/methods.md). Each property asserts it tried its planned
number of inputs, and the last test that the plans add up to at least 10,000.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import mpmath
import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st
from scipy import special as sp

import jaxbc
from jaxbc import boundary, collision, correlations, special
from jaxbc.methods import as_method
from tests.domain_cases import (
    BOUND,
    DOMAIN_SETTINGS,
    FEW_SETTINGS,
    NO_SLIDING_LIMIT,
    N,
    bad_mask,
    count,
    hard_array,
    magnitudes,
    plan,
    planned_total,
    rigid_planar_d_rphi_dr,
    sliding_limit,
)
from tests.reference import rigid_planar

# no xdist_group: the tests share no state but a cache of compiled functions (per process)
pytestmark = [
    pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning"),
    pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning"),
]

DTYPES = [np.float64, np.float32]
EPS = {np.float64: float(np.finfo(np.float64).eps), np.float32: float(np.finfo(np.float32).eps)}

#: (method, law, kinematics) for every method of effective_specularity and what it supports.
COMBOS = [
    ("exact", "rigid", "planar"),
    ("quadrature", "rigid", "planar"),
    ("quadrature", "wu", "planar"),
    ("quadrature", "rigid", "full"),
    ("quadrature", "wu", "full"),
    ("surrogate", "rigid", "planar"),
    ("surrogate", "wu", "planar"),
    ("fit", "rigid", "planar"),
    ("series", "rigid", "planar"),
]
COMBO_IDS = ["-".join(c) for c in COMBOS]

#: Stated float64 errors (README.md / docs/methods.md / the docstrings), and where they hold:
#: (relative error, k_lo, k_hi). The exact closed form: "exact to rounding" (taken as 1e-13).
STATED = {
    ("exact", "rigid", "planar"): (1e-13, 0.0, math.inf),
    ("quadrature", "rigid", "planar"): (1e-10, 0.0, math.inf),
    ("quadrature", "wu", "planar"): (1e-10, 0.0, math.inf),
    ("quadrature", "rigid", "full"): (2.5e-10, 0.0, math.inf),
    ("quadrature", "wu", "full"): (2.5e-10, 0.0, math.inf),
    ("surrogate", "rigid", "planar"): (3.3e-3, 0.01, 1000.0),
    ("surrogate", "wu", "planar"): (1.02e-3, 0.0, 10.0),  # 9.9e-4 for k >= 0.01
    ("fit", "rigid", "planar"): (7.2e-2, 0.0, 10.0),
    ("series", "rigid", "planar"): (1.2e-6, 0.0, 0.1),
}
#: docs/methods.md, float32 against float64 of the same method on r in {0} U [1e-4, 1e3],
#: k in [1e-4, 1e3].
STATED_F32 = {
    ("exact", "rigid", "planar"): 5.2e-7,
    ("quadrature", "rigid", "planar"): 5.0e-7,
    ("quadrature", "wu", "planar"): 2.1e-6,
    ("quadrature", "rigid", "full"): 5.5e-7,
    ("quadrature", "wu", "full"): 1.3e-6,
    ("surrogate", "rigid", "planar"): 4.3e-7,
    ("surrogate", "wu", "planar"): 3.1e-5,
    ("fit", "rigid", "planar"): 8.5e-6,
    ("series", "rigid", "planar"): 4.7e-7,
}
#: Eager, `jit` and `vmap` evaluate the same formula but round differently: under `jit` XLA
#: fuses the elementwise operations (contracting `a*b + c` to FMAs, other vectorised `exp`/`log`)
#: and may reorder the reductions. A quadrature sums about 2 x 24 positive terms; reordering a
#: sum of `n` positive terms moves it by at most `(n - 1) eps` relative, and each term may move
#: by a few ulps: 64 ulps of the result's dtype bounds both (measured: 27 ulps, Wu et al.
#: planar quadrature, float64, r = 0.00248, k = 0.997). Bitwise equality is not promised.
MODE_ULPS = 64
#: Our float32 target for the limits (no stated figure): 2e-5, or the float64 error if larger.
LIMIT_TOL_F32 = 2e-5


def tol_of(combo, dtype) -> float:
    rel = STATED[combo][0]
    return rel if dtype == np.float64 else max(rel, LIMIT_TOL_F32)


def k_range(combo):
    method, law, kin = combo
    m = as_method(method, law, kin)
    lo, hi = m.k_range(law)
    return lo, hi, bool(m.k_hi_open)


def phi(combo):
    """`phi'(r, k)` for a combination, as a function of arrays (the public entry point)."""
    method, law, kin = combo

    def f(r, k):
        return jaxbc.effective_specularity(r, k, law=law, kinematics=kin, method=method)

    return f


_COMPILED: dict = {}


def compiled(key, make):
    """One compiled function per key (function, dtype, mode): the shapes are fixed."""
    if key not in _COMPILED:
        _COMPILED[key] = make()
    return _COMPILED[key]


def report(mask, what: str, **arrays) -> str:
    """The first few offending entries, for a failure message."""
    idx = np.flatnonzero(np.asarray(mask))[:5]
    rows = [", ".join(f"{n}={np.asarray(a).ravel()[i]!r}" for n, a in arrays.items()) for i in idx]
    return f"{what} at {int(np.sum(mask))} of {np.size(mask)} entries, e.g. " + "; ".join(rows)


def check(ok, what: str, **arrays):
    ok = np.asarray(ok)
    assert ok.all(), report(~ok, what, **arrays)


def valid_rk(combo, dtype, *, k_finite=True):
    lo, hi, hi_open = k_range(combo)
    r = hard_array(dtype, signed=True, inf=True)
    k = hard_array(dtype, lo, hi, hi_open=hi_open)
    return st.tuples(r, k)


# ---------------------------------------------------------------------------------------------
# effective_specularity: every method x law x kinematics x dtype
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@pytest.mark.parametrize("combo", COMBOS, ids=COMBO_IDS)
@plan(6 * N)
def test_phi_prime_finite_bounded_even_in_every_mode(combo, dtype):
    """Rows "r", "k", "output" of docs/domain.md: for every real `r` (+-inf included) and every
    finite `k` in the method's range, `phi'` is finite, in `[0, bound]`, even in `r`, 0 at
    `r = +-inf` and at `k = 0`, in its input dtype, and the same eagerly, under `jit` and
    under `vmap`."""
    f = phi(combo)
    fj = compiled((combo, dtype, "jit"), lambda: jax.jit(f))
    fv = compiled((combo, dtype, "vmap"), lambda: jax.jit(jax.vmap(f)))
    bound = BOUND[combo[1]] * (1 + EPS[dtype])  # 1/7 rounded to the dtype may lie above 1/7
    tid = f"finite_bounded_even[{combo}, {dtype.__name__}]"

    @DOMAIN_SETTINGS
    @given(valid_rk(combo, dtype))
    def prop(rk):
        r, k = rk
        r2, k2 = np.concatenate([r, -r]), np.concatenate([k, k])
        outs = {"jit": fj(r2, k2), "vmap": fv(r2, k2), "eager": f(r2, k2)}
        count(tid, 3 * r2.size)
        for mode, out in outs.items():
            assert out.dtype == dtype, (mode, out.dtype)
            out = np.asarray(out, np.float64)
            check(np.isfinite(out), f"{mode}: not finite", r=r2, k=k2, phi=out)
            check((out >= 0) & (out <= bound), f"{mode}: outside [0, {bound}]", r=r2, k=k2, phi=out)
            a, b = out[:N], out[N:]
            check(
                np.abs(a - b) <= 4 * EPS[dtype] * np.abs(a),
                f"{mode}: not even in r",
                r=r,
                k=k,
                at_r=a,
                at_minus_r=b,
            )
            check(out[np.isinf(r2)] == 0, f"{mode}: r=inf not 0", r=r2[np.isinf(r2)])
            check(out[k2 == 0] == 0, f"{mode}: k=0 not 0", r=r2[k2 == 0])
        ref = np.asarray(outs["jit"], np.float64)
        for mode in ("vmap", "eager"):
            out = np.asarray(outs[mode], np.float64)
            check(
                np.abs(out - ref) <= MODE_ULPS * EPS[dtype] * np.abs(ref),
                f"{mode} differs from jit",
                r=r2,
                k=k2,
                jit=ref,
                other=out,
            )

    prop()


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@pytest.mark.parametrize("combo", COMBOS, ids=COMBO_IDS)
@plan(3 * N)
def test_phi_prime_limits(combo, dtype):
    """Row "limits" of docs/domain.md, against limits derived on paper: the all-sliding limit
    (`k -> 0` at any `r`, and `r -> inf` at fixed `k`) and the no-sliding limit
    (`k -> inf` at fixed `r`), within the method's stated error (float32: 2e-5)."""
    method, law, kin = combo
    f = phi(combo)
    fj = compiled((combo, dtype, "jit"), lambda: jax.jit(f))
    lo, hi, hi_open = k_range(combo)
    rel = tol_of(combo, dtype)
    k_small = 1e-8 if dtype == np.float64 else 1e-4
    # results below the normal range carry no relative accuracy (and compiled code flushes them)
    atol = 4 * float(np.finfo(dtype).tiny)
    tid = f"limits[{combo}, {dtype.__name__}]"
    # the series is a series in k: its stated 1e-6 holds for k <= 0.1 only
    k_cap = min(hi, 0.1) if method == "series" else hi

    @DOMAIN_SETTINGS
    @given(
        hard_array(dtype, signed=True),
        hard_array(dtype, 0.0, k_small),
        hard_array(dtype, 0.0, k_cap, hi_open=hi_open and k_cap == hi),
        hard_array(dtype, 0.0, 1e8),
        st.integers(8, 300 if dtype == np.float64 else 36),
    )
    def prop(r, k_tiny, k_any, r_mod, log_k_big):
        count(tid, 3 * N)
        # all sliding: k -> 0
        out = np.asarray(fj(r, k_tiny), np.float64)
        ref = sliding_limit(r, k_tiny, kin)
        check(
            np.abs(out - ref) <= rel * ref + atol,
            f"k -> 0 limit (rel {rel:g})",
            r=r,
            k=k_tiny,
            phi=out,
            limit=ref,
        )
        # all sliding: sqrt3 |r| >= 50 (1 + k), where the limit is exact to rounding
        r_big = np.where(
            # sqrt3 |r| overflows at the largest float: compare |r| with (50/sqrt3)(1 + k)
            np.abs(r.astype(np.float64)) >= 50 / math.sqrt(3) * (1 + k_any.astype(np.float64)),
            r,
            dtype(0),
        )
        out = np.asarray(fj(r_big, k_any), np.float64)
        ref = sliding_limit(r_big, k_any, kin)
        sel = r_big != 0
        if method == "surrogate" or method == "fit":
            sel &= k_any <= STATED[combo][2]
        check(
            (np.abs(out - ref) <= rel * ref + atol)[sel],
            f"r -> inf limit (rel {rel:g})",
            r=r_big[sel],
            k=k_any[sel],
            phi=out[sel],
            limit=ref[sel],
        )
        # no sliding: k >= 1e8 (1 + r^2), relative distance to the limit ~ (1 + r^2)/k
        if math.isinf(hi):
            k_big = np.full(N, dtype(10.0**log_k_big))
            r_nb = np.where(
                k_big.astype(np.float64) >= 1e8 * (1 + r_mod.astype(np.float64) ** 2),
                r_mod,
                dtype(0),
            )
            out = np.asarray(fj(r_nb, k_big), np.float64)
            lim = NO_SLIDING_LIMIT[law]
            # the distance to the limit is O((1 + r^2)/k); Wu et al.'s with a larger constant
            tol = rel + 1e3 * (1 + r_nb.astype(np.float64) ** 2) / k_big.astype(np.float64)
            check(
                np.abs(out - lim) <= tol * lim,
                f"k -> inf limit {lim}",
                r=r_nb,
                k=k_big,
                phi=out,
            )

    prop()


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@pytest.mark.parametrize("combo", [c for c in COMBOS if math.isinf(k_range(c)[1])], ids=str)
@plan(2 * N, FEW_SETTINGS)
def test_phi_prime_at_k_inf_is_the_no_sliding_limit(combo, dtype):
    """Row "k = inf" of docs/domain.md: the no-sliding limit `g'(0)` at every finite `r`, the
    same eagerly and under `jit`; `r = +-inf` with `k = inf` has no joint limit: NaN."""
    f = phi(combo)
    fj = compiled((combo, dtype, "jit"), lambda: jax.jit(f))
    lim = NO_SLIDING_LIMIT[combo[1]]
    rel = tol_of(combo, dtype) if combo[0] == "surrogate" else 8 * EPS[dtype]
    tid = f"k_inf[{combo}, {dtype.__name__}]"

    @FEW_SETTINGS
    @given(hard_array(dtype, signed=True, inf=True))
    def prop(r):
        k = np.full(N, np.inf, dtype)
        count(tid, 2 * N)
        fin = np.isfinite(r)
        out = np.asarray(fj(r, k), np.float64)
        check(np.abs(out[fin] - lim) <= rel * lim, f"jit: k=inf not the limit {lim}", r=r[fin])
        check(np.isnan(out[~fin]), "jit: r=inf, k=inf not NaN", r=r[~fin], phi=out[~fin])
        r_fin = np.where(fin, r, dtype(0))
        eager = np.asarray(f(r_fin, k), np.float64)
        check(np.abs(eager - lim) <= rel * lim, f"eager: k=inf not the limit {lim}", r=r_fin)

    prop()


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@pytest.mark.parametrize("combo", COMBOS, ids=COMBO_IDS)
@plan(2 * N)
def test_phi_prime_bad_inputs_give_nan_or_error(combo, dtype):
    """Rows "NaN", "outside" and "complex" of docs/domain.md: NaN in `r` or `k` gives NaN
    (both modes) at that entry only; `k` outside the method's range raises `ValueError` naming
    `k` eagerly and gives NaN under `jit`; complex arrays raise `ValueError`."""
    f = phi(combo)
    fj = compiled((combo, dtype, "jit"), lambda: jax.jit(f))
    lo, hi, hi_open = k_range(combo)
    tid = f"bad_inputs[{combo}, {dtype.__name__}]"
    # negative values of normal magnitude: compiled code flushes subnormals to zero, so
    # `-1e-317` is `-0.0` under `jit` (docs/domain.md, "Conventions")
    tiny = float(np.finfo(dtype).tiny)
    outside = hard_array(dtype, tiny, inf=True).map(lambda a: -a)
    if math.isfinite(hi):
        above = hard_array(dtype, hi, lo_open=not hi_open, inf=True)
        outside = st.one_of(outside, above)

    @DOMAIN_SETTINGS
    @given(
        valid_rk(combo, dtype), bad_mask(), st.sampled_from(["r_nan", "k_nan", "k_out"]), outside
    )
    def prop(rk, mask, kind, k_bad):
        r0, k0 = rk
        r, k = r0.copy(), k0.copy()
        if kind == "r_nan":
            r[mask] = np.nan
        elif kind == "k_nan":
            k[mask] = np.nan
        else:
            k[mask] = k_bad[mask]
        count(tid, 2 * N)
        out = np.asarray(fj(r, k), np.float64)
        check(np.isnan(out[mask]), f"jit: {kind} not NaN", r=r[mask], k=k[mask], phi=out[mask])
        check(
            np.isfinite(out[~mask]),
            "jit: valid entries beside bad ones not finite",
            r=r[~mask],
            k=k[~mask],
            phi=out[~mask],
        )
        try:
            eager = np.asarray(f(r, k), np.float64)
        except ValueError as err:
            assert kind == "k_out" or "nan" in str(err).lower(), str(err)
            assert "k" in str(err) or "r" in str(err), str(err)
        else:
            assert kind != "k_out", "eager: k outside the method's range accepted"
            check(np.isnan(eager[mask]), f"eager: {kind} not NaN", r=r[mask], k=k[mask])
        # complex arrays (issue 15, item 10)
        for name, args in (("r", (r0.astype(complex), k0)), ("k", (r0, k0.astype(complex)))):
            with pytest.raises(ValueError, match=rf"\b{name}\b"):
                f(jnp.asarray(args[0]), jnp.asarray(args[1]))

    prop()


@pytest.mark.parametrize("combo", COMBOS, ids=COMBO_IDS)
# ids by hand: repr(object()) holds an address, different in every xdist worker
@pytest.mark.parametrize(
    "bad", [None, object(), "0.5", [0.1, "a"]], ids=["None", "object", "str", "list"]
)
def test_phi_prime_non_numbers_rejected_by_name(combo, bad):
    """Row "non-numbers": `None`, objects, strings raise `ValueError` naming the parameter."""
    f = phi(combo)
    with pytest.raises(ValueError, match=r"\br\b"):
        f(bad, 0.5)
    with pytest.raises(ValueError, match=r"\bk\b"):
        f(0.5, bad)


RIGID_PLANAR_APPROX = [c for c in COMBOS if c[1:] == ("rigid", "planar") and c[0] != "exact"]


@pytest.mark.parametrize("combo", RIGID_PLANAR_APPROX, ids="-".join)
@plan(N)
def test_phi_prime_within_stated_error_of_exact(combo):
    """Row "accuracy" of docs/domain.md, float64: every method for the rigid law with the planar
    step within its stated error (plus the exact form's) of the exact closed form, on the `k`
    range where that error is stated, for every real `r`."""
    method = combo[0]
    lo, hi, hi_open = k_range(combo)
    rel, klo, khi = STATED[combo]
    klo = max(klo, lo)
    f_ref = compiled((COMBOS[0], np.float64, "jit"), lambda: jax.jit(phi(COMBOS[0])))
    fj = compiled((combo, np.float64, "jit"), lambda: jax.jit(phi(combo)))
    rel_ex = STATED[COMBOS[0]][0]
    tid = f"accuracy[{combo}]"

    @DOMAIN_SETTINGS
    @given(
        hard_array(np.float64, signed=True),
        hard_array(np.float64, klo, khi, hi_open=hi_open and khi == hi),
    )
    def prop(r, k):
        count(tid, N)
        out = np.asarray(fj(r, k))
        ref = np.asarray(f_ref(r, k))
        check(
            np.abs(out - ref) <= (rel + rel_ex) * ref + 4 * float(np.finfo(np.float64).tiny),
            f"{method} vs exact beyond {rel:g}",
            r=r,
            k=k,
            phi=out,
            exact=ref,
        )

    prop()


def _ncdf_any(x):
    """mpmath's normal CDF for every real `x`: exact 0 or 1 beyond `|x| = 1e100`."""
    if abs(x) > 1e100:
        return mpmath.mpf(1 if x > 0 else 0)
    return mpmath.ncdf(x)


@plan(1, FEW_SETTINGS)
def test_exact_within_rounding_of_mpmath():
    """Row "accuracy" of `exact`: at hard points (`r` from 0 to 1e300, `k` from 1e-300 to
    1e300) the closed form is within 1e-13 of 30-digit mpmath (tests/reference/rigid_planar.py)."""
    fj = compiled((COMBOS[0], np.float64, "jit_scalar"), lambda: jax.jit(phi(COMBOS[0])))

    @FEW_SETTINGS
    @given(magnitudes(np.float64, 0.0, 1e300), magnitudes(np.float64, 1e-300, 1e300))
    def prop(r, k):
        count("accuracy_exact_mpmath", 1)
        v, c = math.sqrt(3) * r, 1 / math.sqrt(1 + k * k) if k < 1e150 else 1 / k
        # where the integral cancels beyond what 40 + a few hundred digits carry, limits
        # derived on paper (docs/model.md) are exact to double precision:
        if v < 1e-8:  # phi'(0, k) = 2 arctan(k) / (7 pi); relative O(v^2) (0.32 v^2, mpmath)
            ref = float(2 * mpmath.atan(mpmath.mpf(k)) / (7 * mpmath.pi))
        elif c * v > 40:  # all sliding: T(cv, k) and N(cv) terms below e^(-800) of the rest
            ref = float(2 * (mpmath.mpf(k) / v) / (7 * mpmath.sqrt(2 * mpmath.pi)))
        elif k < 1e-9:  # k -> 0: (2k / (7 sqrt(2 pi))) erf(v/sqrt2)/v, relative O(k^2)
            ref = float(
                2
                * mpmath.mpf(k)
                * mpmath.erf(v / mpmath.sqrt(2))
                / (7 * mpmath.sqrt(2 * mpmath.pi) * v)
            )
        else:
            # M(v, a) cancels to a part in max(v, 1)/min(a, 1): carry that many more digits
            a = k
            extra = max(0, math.log10(max(v, 1.0))) + max(0, -math.log10(min(a, 1.0)))
            with pytest.MonkeyPatch.context() as patch:
                # mpmath's erfc overflows converting int(x)**2 to float for |x| > ~1e154
                # ("int too large to convert to float", r = 1e8, k = 1.7e187); there P(x) is 0
                # or 1 to far more than 40 + extra digits (Q(x) < e^(-x^2/2) < 10^(-1e307))
                patch.setattr(rigid_planar, "_P", _ncdf_any)
                ref = float(rigid_planar.phi_prime(r, k, dps=40 + int(extra), derivatives=False)[0])
        out = float(fj(np.float64(r), np.float64(k)))
        assert abs(out - ref) <= STATED[COMBOS[0]][0] * ref, (r, k, out, ref)

    prop()


@pytest.mark.parametrize("combo", COMBOS, ids=COMBO_IDS)
@plan(N)
def test_phi_prime_float32_within_stated_error_of_float64(combo):
    """Row "float32" of docs/domain.md: float32 within the stated float32 error
    (docs/methods.md) of the same method in float64 at the same inputs, on the documented grid
    `r in {0} U [1e-4, 1e3]`, `k in [1e-4, 1e3]` (within the method's range)."""
    lo, hi, hi_open = k_range(combo)
    rel32 = STATED_F32[combo]
    f32 = compiled((combo, np.float32, "jit"), lambda: jax.jit(phi(combo)))
    f64 = compiled((combo, np.float64, "jit"), lambda: jax.jit(phi(combo)))
    klo, khi = max(lo, 1e-4), min(hi, 1e3)
    tid = f"float32[{combo}]"

    @DOMAIN_SETTINGS
    # inputs where earlier runs of this property exceeded the stated float32 errors
    @example(np.full(N, 2.9, np.float32), np.full(N, max(klo, min(khi, 0.15004002)), np.float32))
    @example(
        np.full(N, 1.3634315, np.float32),
        np.full(N, 0.5 if hi_open and khi <= 1 else 1.0, np.float32),
    )
    @given(
        hard_array(np.float32, 1e-4, 1e3, signed=True).map(
            lambda a: np.where(np.abs(a) < 1e-4, np.float32(0), a)
        ),
        hard_array(np.float32, klo, khi, hi_open=hi_open and khi == hi),
    )
    def prop(r, k):
        count(tid, N)
        out = np.asarray(f32(r, k), np.float64)
        ref = np.asarray(f64(r.astype(np.float64), k.astype(np.float64)))
        check(
            np.abs(out - ref) <= rel32 * ref,
            f"float32 vs float64 beyond {rel32:g}",
            r=r,
            k=k,
            f32=out,
            f64=ref,
        )

    prop()


def _gradient_settings(combo, dtype):
    # the costliest gradients (full kinematics, the Wu et al. law: 20-35 s each under -n 2 on
    # the loaded machine at 4 examples) take 2 examples of 256 values each
    return FEW_SETTINGS if combo[2] == "full" or combo[1] == "wu" else DOMAIN_SETTINGS


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@pytest.mark.parametrize("combo", COMBOS, ids=COMBO_IDS)
@plan(2 * N, _gradient_settings)
def test_phi_prime_gradients(combo, dtype):
    """Row "derivatives" of docs/domain.md: `d/dr` and `d/dk` finite for every finite `r`
    (`r = +-inf` included: 0) and `k` in range (`k = 0` included), `d/dr` odd in `r`,
    `d/dk >= 0` for the rigid law (larger `k` clips less), and for the rigid planar law
    `d(r phi')/dr = (4/7) T(c v, k)` (docs/model.md, SciPy's Owen's T) within the stated error."""
    method, law, kin = combo
    f = phi(combo)
    g = compiled(
        (combo, dtype, "grad"),
        lambda: jax.jit(jax.vmap(jax.value_and_grad(lambda r, k: f(r, k), argnums=(0, 1)))),
    )
    tid = f"gradients[{combo}, {dtype.__name__}]"
    settings_ = _gradient_settings(combo, dtype)

    @settings_
    @given(valid_rk(combo, dtype))
    def prop(rk):
        r, k = rk
        r2, k2 = np.concatenate([r, -r]), np.concatenate([k, k])
        val, (dr, dk) = g(r2, k2)
        count(tid, r2.size)
        val, dr, dk = (np.asarray(a, np.float64) for a in (val, dr, dk))
        check(np.isfinite(dr), "d/dr not finite", r=r2, k=k2, dr=dr)
        check(np.isfinite(dk), "d/dk not finite", r=r2, k=k2, dk=dk)
        check(
            np.abs(dr[:N] + dr[N:]) <= 8 * EPS[dtype] * np.abs(dr[:N]),
            "d/dr not odd in r",
            r=r,
            k=k,
            dr=dr[:N],
            dr_minus=dr[N:],
        )
        if law == "rigid" and method in ("exact", "quadrature"):
            scale = np.maximum(val / np.maximum(k2, 1.0), np.finfo(dtype).tiny)
            check(dk >= -1e3 * EPS[dtype] * scale, "d/dk < 0 (rigid)", r=r2, k=k2, dk=dk)
        if law == "rigid" and kin == "planar" and method in ("exact", "quadrature"):
            # where d/dr is a normal number (at r = 1e300 it underflows to 0: no identity)
            fin = np.isfinite(r2) & (val >= np.abs(r2) * 1e3 * np.finfo(dtype).tiny)
            lhs = np.where(fin, val + np.where(fin, r2, 0) * dr, 0.0)
            rhs = np.where(fin, rigid_planar_d_rphi_dr(np.where(fin, r2, 0), k2), 0.0)
            tol = max(STATED[combo][0], 1e-12) if dtype == np.float64 else 1e-4
            check(
                np.abs(lhs - rhs) <= tol * val + 4 * np.finfo(dtype).tiny,
                "d(r phi')/dr != (4/7) T(cv, k)",
                r=r2,
                k=k2,
                lhs=lhs,
                rhs=rhs,
            )

    prop()


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@pytest.mark.parametrize("combo", COMBOS, ids=COMBO_IDS)
@plan(N, FEW_SETTINGS)
def test_phi_prime_second_derivatives_finite_symmetric(combo, dtype):
    """Row "second derivatives" of docs/domain.md (issue 23, class 2): the Hessian in `(r, k)`
    is finite for `|r| <= 1e6` and `k` in the method's range within `[1e-6, 1e6]` (beyond,
    second derivatives overflow or are not yet finite), symmetric, and `d2/dr dk` is 0 at
    `r = 0` (odd in `r`). Its values, and `jacrev(jacfwd)`, are checked against mpmath and
    gradient differences in tests/test_second_derivatives.py."""
    f = phi(combo)
    scalar = lambda x: f(x[0], x[1])  # noqa: E731
    h_fr = compiled((combo, dtype, "hess"), lambda: jax.jit(jax.vmap(jax.hessian(scalar))))
    tid = f"second[{combo}, {dtype.__name__}]"

    lo, hi, hi_open = k_range(combo)

    @FEW_SETTINGS
    @given(
        hard_array(dtype, 0.0, 1e6, signed=True),
        hard_array(dtype, max(lo, 1e-6), min(hi, 1e6), hi_open=hi_open and hi <= 1e6),
    )
    def prop(r, k):
        count(tid, N)
        x = np.stack([r, k], axis=-1)
        H1 = np.asarray(h_fr(x), np.float64)
        check(np.isfinite(H1).all(axis=(1, 2)), "Hessian not finite", r=r, k=k)
        big = np.max(np.abs(H1), axis=(1, 2)) + np.finfo(dtype).tiny
        tol = 1e3 * EPS[dtype] * big
        check(np.abs(H1[:, 0, 1] - H1[:, 1, 0]) <= tol, "Hessian not symmetric", r=r, k=k)
        at_0 = r == 0
        check(~at_0 | (np.abs(H1[:, 0, 1]) <= tol), "d2/dr dk not 0 at r = 0", r=r, k=k)

    prop()


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@pytest.mark.parametrize("combo", COMBOS, ids=COMBO_IDS)
@plan(2 * N, FEW_SETTINGS)
def test_phi_prime_debug_nans(combo, dtype):
    """Row "JAX's debugging modes" of docs/domain.md (issue 23, class 1): with
    `jax_debug_nans` on, valid input (every real `r`, `+-inf` included, and `k` in range)
    creates no NaN in any branch, eagerly or in the value and gradient under `jit`."""
    f = phi(combo)
    g = compiled(
        (combo, dtype, "grad-dn"),
        lambda: jax.jit(jax.vmap(jax.value_and_grad(lambda r, k: f(r, k), argnums=(0, 1)))),
    )
    tid = f"debug_nans[{combo}, {dtype.__name__}]"

    @FEW_SETTINGS
    @given(valid_rk(combo, dtype))
    def prop(rk):
        r, k = rk
        with jax.debug_nans(True):
            try:
                f(r, k)
                g(r, k)
            except FloatingPointError as err:  # pragma: no cover - the failure reported
                raise AssertionError(f"{combo} {dtype.__name__}: {err}; r={r!r}, k={k!r}") from None
        count(tid, 2 * N)

    prop()


# ---------------------------------------------------------------------------------------------
# wall models: one wall, every law x kinematics x dtype
# ---------------------------------------------------------------------------------------------

WALL_CASES = [("rigid", "planar"), ("wu", "planar"), ("rigid", "full"), ("wu", "full")]
_LAWS = {"rigid": jaxbc.RigidBody, "wu": jaxbc.WuEtAl}
_WALLS: dict = {}


def _wall(law, kin, dtype, mu=0.3, e_w=0.9):
    key = (law, kin, dtype, mu, e_w)
    if key not in _WALLS:
        obj = _LAWS[law](dtype(mu), dtype(e_w))
        rtol = 1e-10 if dtype == np.float64 else 1e-5
        _WALLS[key] = (obj, jaxbc.wall_model(obj, kinematics=kin, rtol=rtol), rtol)
    return _WALLS[key]


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@pytest.mark.parametrize("case", WALL_CASES, ids=["-".join(c) for c in WALL_CASES])
@plan(8 * N, FEW_SETTINGS)
def test_wall_model_domain(case, dtype):
    """Rows of `wall_model` in docs/domain.md: for every real `r`, finite, in `[0, bound]`,
    even, 0 at `r = +-inf`, NaN for NaN, `d/dr` finite, and within its `rtol` plus the
    quadrature's stated error of the quadrature (float64)."""
    law, kin = case
    law_obj, wm, rtol = _wall(law, kin, dtype)

    def f(r):
        return jaxbc.effective_specularity(r, law=law_obj, method=wm)

    fj = compiled((case, dtype, "wm"), lambda: jax.jit(f))
    fg = compiled((case, dtype, "wm_grad"), lambda: jax.jit(jax.vmap(jax.grad(f))))
    quad = compiled(
        (case, dtype, "wm_quad"),
        lambda: jax.jit(
            lambda r: jaxbc.effective_specularity(
                r, law=law_obj, kinematics=kin, method="quadrature"
            )
        ),
    )
    rel_q = STATED[("quadrature", law, kin)][0]
    tid = f"wall_model[{case}, {dtype.__name__}]"

    @FEW_SETTINGS
    @given(hard_array(dtype, signed=True, inf=True), bad_mask())
    def prop(r, mask):
        r2 = np.concatenate([r, -r])
        out = np.asarray(fj(r2), np.float64)
        eager = np.asarray(f(r2), np.float64)
        count(tid, 4 * r2.size)
        check(np.isfinite(out), "not finite", r=r2, phi=out)
        bound = BOUND[law] * (1 + EPS[dtype])
        check((out >= 0) & (out <= bound), "outside bounds", r=r2, phi=out)
        check(out[:N] == out[N:], "not even", r=r, a=out[:N], b=out[N:])
        check(out[np.isinf(r2)] == 0, "r=inf not 0", r=r2)
        check(np.abs(eager - out) <= 16 * EPS[dtype] * out, "eager != jit", r=r2)
        dr = np.asarray(fg(r2), np.float64)
        check(np.isfinite(dr), "d/dr not finite", r=r2, dr=dr)
        if dtype == np.float64:
            ref = np.asarray(quad(r2), np.float64)
            check(
                np.abs(out - ref) <= (rtol + rel_q) * ref + 4 * float(np.finfo(dtype).tiny),
                f"wall model vs quadrature beyond {rtol + rel_q:g}",
                r=r2,
                wm=out,
                quad=ref,
            )
        rn = r.copy()
        rn[mask] = np.nan
        check(np.isnan(np.asarray(fj(rn))[mask]), "NaN r not NaN", r=rn)

    prop()


@pytest.mark.parametrize("k", [0.0, 1e-4, 1.0, 100.0, 1e4], ids=str)
@pytest.mark.parametrize("case", WALL_CASES, ids=["-".join(c) for c in WALL_CASES])
@plan(1, 1)
def test_wall_model_builds_for_every_wall(case, k):
    """Row "law" of `wall_model`: every valid wall, `k` from 0 to 1e4, builds at the default
    `rtol = 1e-10` and certifies it (issue 15, item 12)."""
    law, kin = case
    mu = k / (3.5 * 1.9)
    obj = _LAWS[law](mu, 0.9)
    wm = jaxbc.wall_model(obj, kinematics=kin)
    count(f"wall_build[{case}, {k}]", 1)
    assert float(wm.max_rel_error) <= 1e-10
    r = np.array([0.0, 1e-300, 0.5, 3.0, 1e4, 1e300, np.inf])
    out = np.asarray(jaxbc.effective_specularity(r, law=obj, method=wm))
    assert np.all(np.isfinite(out)) and np.all((out >= 0) & (out <= BOUND[law])), out


# ---------------------------------------------------------------------------------------------
# specularity with spin, the wall terms and their derivatives
# ---------------------------------------------------------------------------------------------

SPIN_METHODS = [("rigid", "auto"), ("wu", "quadrature")]


def _cap(dtype) -> float:
    # products of two inputs (d_p * dudn, rho_p * theta^1.5 ...) stay finite below this
    return float(np.finfo(dtype).max) ** 0.25


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@pytest.mark.parametrize("law,method", SPIN_METHODS, ids=["rigid", "wu"])
@plan(4 * N, FEW_SETTINGS)
def test_specularity_times_slip_finite_with_and_without_spin(law, method, dtype):
    """Rows of `specularity_times_slip` / `specularity` / `normalised_slip`: for finite
    `u_slip` (0 included), `theta >= 0` (0 included), `mu >= 0`, `e_w in [0, 1]`, `d_p > 0` and
    finite `dudn`, `phi u_slip` is finite, has the sign of the contact slip
    `u = u_slip - d_p dudn / 4` and `|phi u_slip| <= bound |u|`; without spin `specularity` is
    `phi'(normalised_slip)` in `[0, bound]`. Derivatives in `u_slip`, `theta > 0`, `mu`, `e_w`
    and `dudn` are finite."""
    cap = _cap(dtype)
    tid = f"spin[{law}, {dtype.__name__}]"

    def phi_u(u, th, mu, e, d, du):
        return jaxbc.specularity_times_slip(
            u, th, mu=mu, e_w=e, d_p=d, dudn=du, law=law, method=method
        )

    def phi_plain(u, th, mu, e):
        return jaxbc.specularity(u, th, mu=mu, e_w=e, law=law, method=method)

    fj = compiled((law, dtype, "phi_u"), lambda: jax.jit(phi_u))
    fp = compiled((law, dtype, "phi_plain"), lambda: jax.jit(phi_plain))
    grads = compiled(
        (law, dtype, "phi_u_grad"),
        lambda: jax.jit(jax.vmap(jax.grad(phi_u, argnums=(0, 1, 2, 3, 5)))),
    )

    @FEW_SETTINGS
    @given(
        hard_array(dtype, 0.0, cap, signed=True),
        hard_array(dtype, 0.0, cap),
        hard_array(dtype, 0.0, 1e3),
        hard_array(dtype, 0.0, 1.0),
        hard_array(dtype, float(np.finfo(dtype).tiny), 1.0),
        hard_array(dtype, 0.0, cap, signed=True),
    )
    def prop(u, th, mu, e, d, du):
        count(tid, 4 * N)
        out = np.asarray(fj(u, th, mu, e, d, du), np.float64)
        ud, spin = u.astype(np.float64), 0.25 * d.astype(np.float64) * du.astype(np.float64)
        # as compiled code takes them (docs/domain.md, "Subnormal numbers"): subnormal values
        # of the dtype are 0 (u_slip = -1e-38 in float32 beside a spin of 2.3e-37)
        tiny = float(np.finfo(dtype).tiny)
        ud, spin = (np.where(np.abs(a) < tiny, 0.0, a) for a in (ud, spin))
        uc = ud - spin
        # the sign of the contact slip is unambiguous where it exceeds the rounding of u - spin
        clear = np.abs(uc) > 4 * EPS[dtype] * (np.abs(ud) + np.abs(spin))
        check(np.isfinite(out), "phi u not finite", u=u, theta=th, mu=mu, e_w=e, d_p=d, dudn=du)
        check(
            (out * np.sign(uc) >= 0) | ~clear,
            "phi u against the contact slip",
            u=u,
            d_p=d,
            dudn=du,
            out=out,
        )
        check(
            np.abs(out) <= BOUND[law] * (np.abs(uc) + 4 * EPS[dtype] * (np.abs(ud) + np.abs(spin))),
            "|phi u| > bound |u|",
            u=u,
            d_p=d,
            dudn=du,
            out=out,
        )
        plain = np.asarray(fp(u, th, mu, e), np.float64)
        check(
            np.isfinite(plain) & (plain >= 0) & (plain <= BOUND[law]),
            "phi without spin not in [0, bound]",
            u=u,
            theta=th,
            mu=mu,
            e_w=e,
            phi=plain,
        )
        th_pos = np.where(th > 0, th, dtype(1))
        for name, gr in zip(
            ["u_slip", "theta", "mu", "e_w", "dudn"], grads(u, th_pos, mu, e, d, du), strict=True
        ):
            gr = np.asarray(gr, np.float64)
            check(
                np.isfinite(gr),
                f"d/d{name} not finite",
                u=u,
                theta=th_pos,
                mu=mu,
                e_w=e,
                d_p=d,
                dudn=du,
                grad=gr,
            )

    prop()


def _alpha_pairs(dtype):
    """`(alpha, alpha_max)` with `0 <= alpha < alpha_max <= 1`: `alpha = 0`, the float just
    below `alpha_max`, and `alpha_max (1 - s)` for hard `s` in (0, 1]."""
    am = hard_array(dtype, float(np.finfo(dtype).tiny), 1.0)
    s = hard_array(dtype, 0.0, 1.0, lo_open=True)
    pick = st.lists(st.sampled_from([0, 1, 2, 2]), min_size=N, max_size=N).map(np.asarray)

    def build(t):
        am, s, pick = t
        below = np.nextafter(am, dtype(0))
        alpha = np.where(pick == 0, dtype(0), np.where(pick == 1, below, am * (1 - s)))
        alpha = np.minimum(alpha.astype(dtype), below)
        return alpha.astype(dtype), am

    return st.tuples(am, s, pick).map(build)


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@plan(6 * N, FEW_SETTINGS)
def test_wall_terms_finite_signed_and_differentiable(dtype):
    """Rows of `bagnold_g0`, `collisional_wall_stress`, `wall_dissipation`,
    `granular_energy_flux`: for `0 <= alpha < alpha_max` (`alpha = 0` and the float just below
    `alpha_max` included), `g0 >= 1` finite, `S` finite along `u_slip`, `D >= 0` finite, the
    flux finite; every derivative of the wall terms (`d/dalpha` at `alpha = 0` included,
    `d/dtheta` for `theta > 0`, `d/dmu`) finite."""
    cap = _cap(dtype)
    tid = f"wall_terms[{dtype.__name__}]"

    def terms(u, th, a, am, mu, e):
        kw = dict(rho_p=dtype(2500.0), alpha_max=am)
        g0 = boundary.bagnold_g0(a, am)
        s = boundary.collisional_wall_stress(u, th, a, mu=mu, e_w=e, **kw)
        s_phi = boundary.collisional_wall_stress(u, th, a, phi=dtype(0.5), **kw)
        d = boundary.wall_dissipation(u, th, a, e_w=e, **kw)
        q = boundary.granular_energy_flux(u, th, a, mu=mu, e_w=e, **kw)
        return g0, s, s_phi, d, q

    fj = compiled(("terms", dtype), lambda: jax.jit(terms))

    def scalar(u, th, a, am, mu, e):
        # g0 itself is left out: d g0/dalpha = g0^2 x^(-2/3) / (3 alpha_max) is +inf at alpha = 0
        return sum(jnp.sum(t) for t in terms(u, th, a, am, mu, e)[1:])

    gj = compiled(
        ("terms_grad", dtype), lambda: jax.jit(jax.vmap(jax.grad(scalar, argnums=(0, 1, 2, 4))))
    )

    @FEW_SETTINGS
    @given(
        hard_array(dtype, 0.0, cap, signed=True),
        hard_array(dtype, 0.0, cap),
        _alpha_pairs(dtype),
        hard_array(dtype, 0.0, 1e3),
        hard_array(dtype, 0.0, 1.0),
    )
    def prop(u, th, aam, mu, e):
        a, am = aam
        count(tid, 6 * N)
        g0, s, s_phi, d, q = (np.asarray(t, np.float64) for t in fj(u, th, a, am, mu, e))
        inputs = dict(u=u, theta=th, alpha=a, alpha_max=am, mu=mu, e_w=e)
        check(np.isfinite(g0) & (g0 >= 1), "g0 not finite >= 1", **inputs, g0=g0)
        for name, t in (("S", s), ("S(phi)", s_phi)):
            check(np.isfinite(t), f"{name} not finite", **inputs, out=t)
            check(t * np.sign(u) >= 0, f"{name} against u_slip", **inputs, out=t)
        check(np.isfinite(d) & (d >= 0), "D not finite >= 0", **inputs, out=d)
        check(np.isfinite(q), "energy flux not finite", **inputs, out=q)
        # d/dTheta is checked for Theta > 0; a subnormal Theta is 0 in compiled code (domain.md)
        th_pos = np.where(th >= np.finfo(dtype).tiny, th, dtype(1))
        # the derivatives scale as rho_p (1 + |u|) (1 + Theta)^1.5 / alpha_max (e.g. dD/dalpha at
        # alpha = 0 is (pi sqrt3 / 4) rho_p (1 - e_w^2) Theta^1.5 / alpha_max): where that is not
        # a float (alpha_max near the smallest normal) the true derivative is +-inf, never NaN
        scale = 2500.0 * (1 + np.abs(u.astype(np.float64))) * (1 + th_pos.astype(np.float64)) ** 1.5
        # and near packing as g0^2: where the scale is not a float, intermediate infinities can
        # meet a zero factor (u_slip = 0) and give NaN; docs/domain.md states this corner
        scale = scale * np.minimum(g0, np.finfo(np.float64).max ** 0.25) ** 2
        fits = scale < 1e-3 * np.finfo(dtype).max * am.astype(np.float64)
        for name, gr in zip(
            ["u_slip", "theta", "alpha", "mu"], gj(u, th_pos, a, am, mu, e), strict=True
        ):
            gr = np.asarray(gr, np.float64)
            check(np.isfinite(gr) | ~fits, f"d/d{name} not finite", **inputs, grad=gr)

    prop()


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@plan(2 * N)
def test_wall_terms_bad_alpha(dtype):
    """Row "outside" of the wall terms: `alpha >= alpha_max`, `alpha < 0`, `alpha_max` outside
    `(0, 1]` or NaN: `ValueError` eagerly, NaN under `jit`."""
    fj = compiled(("g0", dtype), lambda: jax.jit(boundary.bagnold_g0))

    @DOMAIN_SETTINGS
    @given(
        _alpha_pairs(dtype),
        bad_mask(),
        st.sampled_from(["above", "neg", "am", "nan"]),
        hard_array(dtype, float(np.finfo(dtype).tiny), inf=True),
    )
    def prop(aam, mask, kind, x):
        a, am = (t.copy() for t in aam)
        if kind == "above":
            a[mask] = (am + x)[mask] if np.isfinite(x).all() else am[mask]
            a[mask] = np.maximum(a[mask], am[mask])
        elif kind == "neg":
            a[mask] = -x[mask]
        elif kind == "am":
            am[mask] = np.where(x[mask] > 1, x[mask], -x[mask])
        else:
            a[mask] = np.nan
        count(f"bad_alpha[{dtype.__name__}]", 2 * N)
        out = np.asarray(fj(a, am))
        check(
            np.isnan(out[mask]),
            f"jit: {kind} not NaN",
            alpha=a[mask],
            alpha_max=am[mask],
            g0=out[mask],
        )
        try:
            eager = np.asarray(boundary.bagnold_g0(a, am))
        except ValueError as err:
            assert "alpha" in str(err)
        else:
            assert kind == "nan", f"eager: {kind} accepted"
            check(np.isnan(eager[mask]), "eager: NaN alpha not NaN", alpha=a[mask])

    prop()


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@plan(2 * N)
def test_stress_ratios_finite_even_bounded(dtype):
    """Rows of `jenkins_sliding_ratio`, `jenkins_no_sliding_ratio`, `stress_ratio`,
    `normalised_stress_ratio`: finite for finite `r`, `>= 0`, even in `r`; with
    `phi' = phi'(r, k)` (exact), `R <= max(k, ...)`: `R -> k` from below as `r -> inf`."""
    cap = _cap(dtype)

    def ratios(r, k, e):
        p = jaxbc.effective_specularity(r, k)
        return (
            boundary.jenkins_no_sliding_ratio(r, e),
            boundary.stress_ratio(r, p, e),
            boundary.normalised_stress_ratio(r, p, e),
        )

    fj = compiled(("ratios", dtype), lambda: jax.jit(ratios))

    @DOMAIN_SETTINGS
    @given(
        hard_array(dtype, 0.0, cap, signed=True),
        hard_array(dtype, 0.0, 1e3),
        hard_array(dtype, 0.0, 1.0),
    )
    def prop(r, k, e):
        count(f"ratios[{dtype.__name__}]", 2 * N)
        a = [np.asarray(t, np.float64) for t in fj(r, k, e)]
        b = [np.asarray(t, np.float64) for t in fj(-r, k, e)]
        for name, x, y in zip(["no_sliding", "stress_ratio", "R"], a, b, strict=True):
            check(np.isfinite(x) & (x >= 0), f"{name} not finite >= 0", r=r, k=k, e_w=e, out=x)
            check(x == y, f"{name} not even", r=r, k=k, e_w=e)
        big_r = a[2]
        check(
            big_r <= k * (1 + 1e3 * EPS[dtype]) + 1e3 * np.finfo(dtype).tiny,
            "R above k",
            r=r,
            k=k,
            R=big_r,
        )

    prop()


# ---------------------------------------------------------------------------------------------
# special functions, correlations, collision laws
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@plan(3 * N)
def test_erf_over_x_everywhere(dtype):
    """Row `erf_over_x`: every real `x` (+-inf: 0), even, in `[0, 2/sqrt(pi)]`, SciPy's
    `erf(x)/x` to a few ulps, derivative finite (0 at `x = 0`); NaN gives NaN."""
    f = compiled(("erf_over_x", dtype), lambda: jax.jit(special.erf_over_x))
    g = compiled(
        ("erf_over_x_grad", dtype), lambda: jax.jit(jax.vmap(jax.grad(special.erf_over_x)))
    )

    @DOMAIN_SETTINGS
    @given(hard_array(dtype, signed=True, inf=True))
    def prop(x):
        count(f"erf_over_x[{dtype.__name__}]", 3 * N)
        out = np.asarray(f(x), np.float64)
        xd = x.astype(np.float64)
        with np.errstate(invalid="ignore", divide="ignore"):
            ref = np.where(np.abs(xd) < 1e-8, 2 / math.sqrt(math.pi), sp.erf(xd) / xd)
        ref = np.where(np.isinf(xd), 0.0, ref)
        check(
            np.isfinite(out) & (out >= 0) & (out <= 2 / math.sqrt(math.pi) * (1 + EPS[dtype])),
            "not finite in [0, 2/sqrt(pi)]",
            x=x,
            out=out,
        )
        check(
            np.abs(out - ref) <= 8 * EPS[dtype] * ref + np.finfo(dtype).tiny,
            "not erf(x)/x",
            x=x,
            out=out,
            ref=ref,
        )
        check(np.asarray(f(-x)) == np.asarray(f(x)), "not even", x=x)
        check(np.isfinite(np.asarray(g(x))), "derivative not finite", x=x)
        xn = x.copy()
        xn[0] = np.nan
        assert np.isnan(np.asarray(f(xn))[0])

    prop()


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@plan(N)
def test_erfc_pieces_in_range(dtype):
    """Row `erfc_pieces`: on `[1, 6.5]`, `exp(-w^2)` and `erfc(w)` to the stated 1e-16
    (float64) / 1e-8 (float32) plus rounding."""
    f = compiled(("erfc_pieces", dtype), lambda: jax.jit(special.erfc_pieces))

    @DOMAIN_SETTINGS
    @given(hard_array(dtype, 1.0, 6.5))
    def prop(w):
        count(f"erfc_pieces[{dtype.__name__}]", N)
        gauss, erfc = (np.asarray(t, np.float64) for t in f(jnp.asarray(w)))
        wd = w.astype(np.float64)
        tol = (1e-16 if dtype == np.float64 else 1e-8) + 8 * EPS[dtype]
        check(np.abs(erfc - sp.erfc(wd)) <= tol * sp.erfc(wd), "erfc", w=w, out=erfc)
        check(np.abs(gauss - np.exp(-wd * wd)) <= tol * np.exp(-wd * wd), "exp(-w^2)", w=w)

    prop()


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@plan(3 * N)
def test_correlations_raw_functions(dtype):
    """Rows of `phi0_eq44`, `phi_prime_fit`, `phi_prime_series`: on their meaningful ranges
    (`0 <= k <= 10`, `k < 1` for the series) finite, even in `r`, in `[0, 1/7]`."""
    fns = compiled(
        ("correlations", dtype),
        lambda: jax.jit(
            lambda r, k, ks: (
                correlations.phi0_eq44(k),
                correlations.phi_prime_fit(r, k),
                correlations.phi_prime_series(r, ks),
            )
        ),
    )

    @DOMAIN_SETTINGS
    @given(
        hard_array(dtype, signed=True, inf=True),
        hard_array(dtype, 0.0, 10.0),
        hard_array(dtype, 0.0, 1.0, hi_open=True),
    )
    def prop(r, k, ks):
        count(f"correlations[{dtype.__name__}]", 3 * N)
        a = [np.asarray(t, np.float64) for t in fns(r, k, ks)]
        b = [np.asarray(t, np.float64) for t in fns(-r, k, ks)]
        for name, x, y in zip(
            ["phi0_eq44", "phi_prime_fit", "phi_prime_series"], a, b, strict=True
        ):
            check(
                np.isfinite(x) & (x >= 0) & (x <= 1 / 7),
                f"{name} not in [0, 1/7]",
                r=r,
                k=k,
                k_series=ks,
                out=x,
            )
            check(x == y, f"{name} not even", r=r, k=k)

    prop()


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@pytest.mark.parametrize("law", ["rigid", "wu"])
@plan(2 * N)
def test_collision_law_impulse_ratio(law, dtype):
    """Rows of `RigidBody`, `WuEtAl`: `g(psi)` in `[0, 1]`, even, finite for every real `psi`
    (+-inf: 1), NaN gives NaN; `k_parameter` the plain product."""
    obj = _LAWS[law](dtype(0.3), dtype(0.9))
    f = compiled(("g", law, dtype), lambda: jax.jit(obj.g))

    @DOMAIN_SETTINGS
    @given(hard_array(dtype, signed=True, inf=True))
    def prop(psi):
        count(f"g[{law}, {dtype.__name__}]", 2 * N)
        out = np.asarray(f(psi))
        check(np.isfinite(out) & (out >= 0) & (out <= 1), "g not in [0, 1]", psi=psi, g=out)
        check(out == np.asarray(f(-psi)), "g not even", psi=psi)
        check(out[np.isinf(psi)] == 1, "g(inf) != 1", psi=psi)
        pn = psi.copy()
        pn[0] = np.nan
        assert np.isnan(np.asarray(f(pn))[0])

    prop()


@pytest.mark.parametrize("dtype", DTYPES, ids=["f64", "f32"])
@pytest.mark.parametrize("law", ["rigid", "wu"])
@plan(3 * N)
def test_single_collision_finite_and_coulomb_bounded(law, dtype):
    """Rows of the single-collision methods: for `c_n > 0`, finite `c_t` and spin, `mu >= 0`
    (`mu = 0` included) and `e_w` in `[0, 1]`, the tangential momentum `M_t` (Eq. 33-34) is
    finite, along the contact slip `c_t - R omega`, within Coulomb's bound
    `|M_t| <= mu (1 + e_w) c_n`; the rebound is finite; `d/dmu` and `d/dc_t` finite."""
    cap = _cap(dtype)

    def impact(c_n, c_t, spin, mu, e):
        obj = _LAWS[law](mu, e)
        return obj.tangential_impulse(c_n, c_t, spin), obj.rebound(c_n, c_t, spin)

    fj = compiled(("impact", law, dtype), lambda: jax.jit(impact))
    gj = compiled(
        ("impact_grad", law, dtype),
        lambda: jax.jit(jax.vmap(jax.grad(lambda *a: impact(*a)[0], argnums=(1, 3)))),
    )

    @DOMAIN_SETTINGS
    @given(
        hard_array(dtype, float(np.finfo(dtype).tiny), cap),
        hard_array(dtype, 0.0, cap, signed=True),
        hard_array(dtype, 0.0, cap, signed=True).map(lambda a: np.where(np.abs(a) > 1, 0, a)),
        hard_array(dtype, 0.0, 1e3),
        hard_array(dtype, 0.0, 1.0),
    )
    def prop(c_n, c_t, spin, mu, e):
        count(f"impact[{law}, {dtype.__name__}]", 3 * N)
        m_t, reb = fj(c_n, c_t, spin, mu, e)
        m_t = np.asarray(m_t, np.float64)
        inputs = dict(c_n=c_n, c_t=c_t, spin=spin, mu=mu, e_w=e)
        check(np.isfinite(m_t), "M_t not finite", **inputs, m_t=m_t)
        slip = c_t.astype(np.float64) - spin
        check(m_t * np.sign(slip) >= 0, "M_t against the contact slip", **inputs, m_t=m_t)
        coulomb = mu.astype(np.float64) * (1 + e.astype(np.float64)) * c_n
        check(np.abs(m_t) <= coulomb * (1 + 8 * EPS[dtype]), "|M_t| above Coulomb", **inputs)
        for name, x in zip(["c_n,r", "c_t,r", "R omega_r"], reb, strict=True):
            check(np.isfinite(np.asarray(x)), f"rebound {name} not finite", **inputs)
        for name, gr in zip(["c_t", "mu"], gj(c_n, c_t, spin, mu, e), strict=True):
            check(np.isfinite(np.asarray(gr)), f"d M_t/d{name} not finite", **inputs)

    prop()


@plan(3, 1)
def test_k_parameter_is_the_plain_product():
    """Row `k_parameter`: `3.5 mu (1 + e_w)` for any numbers, no check."""
    count("k_parameter", 3)
    assert collision.k_parameter(0.3, 0.9) == 3.5 * 0.3 * 1.9
    assert collision.k_parameter(-1.0, 2.0) == -10.5
    assert np.isnan(collision.k_parameter(np.nan, 0.9))


@pytest.mark.parametrize("law", ["rigid", "wu"])
@pytest.mark.parametrize(
    "field,bad",
    [
        ("mu", -1.0),
        ("mu", -np.inf),
        ("mu", None),
        ("mu", 0.3 + 0j),
        ("mu", jnp.asarray([0.3 + 0j])),
        ("mu", "0.3"),
        ("e_w", 1.5),
        ("e_w", -0.1),
        ("e_w", None),
        ("e_w", jnp.asarray([0.9 + 0j])),
    ],
    ids=repr,
)
def test_collision_law_rejects_bad_parameters(law, field, bad):
    """Row "outside" of the laws: `mu < 0`, `e_w` outside `[0, 1]`, complex, strings:
    `ValueError` naming the parameter (issue 15, items 10-11), `None` included: pytrees are
    validated once, at construction, and rebuilt by JAX without it."""
    kw = {"mu": 0.3, "e_w": 0.9, field: bad}
    with pytest.raises(ValueError, match=field):
        _LAWS[law](kw["mu"], kw["e_w"])


# ---------------------------------------------------------------------------------------------
# Monte Carlo, solvers
# ---------------------------------------------------------------------------------------------


@plan(N, FEW_SETTINGS)
def test_montecarlo_within_its_error_bar():
    """Row `MonteCarlo`: for hard `r` and `k` (rigid, planar), the estimate is
    finite, its standard error finite and >= 0, and the exact value lies within 6 standard
    errors (plus 1e-15 for the all-exact cases, e.g. `k = 0`)."""
    n = 20_000

    def one(key, r, k):
        return jaxbc.MonteCarlo(key, n_samples=n).estimate(r, k)

    fm = compiled("mc", lambda: jax.jit(jax.vmap(one)))
    fe = compiled((COMBOS[0], np.float64, "jit"), lambda: jax.jit(phi(COMBOS[0])))

    @FEW_SETTINGS
    @given(
        hard_array(np.float64, 0.0, 1e300, signed=True),
        hard_array(np.float64, 0.0, 1e300),
        st.integers(0, 2**31 - 1),
    )
    def prop(r, k, seed):
        count("montecarlo", N)
        keys = jax.random.split(jax.random.key(seed), N)
        est, se = (np.asarray(t) for t in fm(keys, r, k))
        ref = np.asarray(fe(r, k))
        check(
            np.isfinite(est) & np.isfinite(se) & (se >= 0),
            "MC not finite",
            r=r,
            k=k,
            est=est,
            se=se,
        )
        check(
            np.abs(est - ref) <= 6 * se + 1e-15 + 1e-12 * ref,
            "MC off its error bar",
            r=r,
            k=k,
            est=est,
            se=se,
            exact=ref,
        )

    prop()


_FLOW_FIELDS = {
    "wall_speed": "flow",
    "gap": "flow",
    "alpha_mean": "flow",
    "e": "material",
    "d_p": "material",
    "rho_p": "material",
    "alpha_max": "material",
    "mu": "wall",
    "e_w": "wall",
}


@pytest.mark.parametrize(
    "bad", [math.nan, math.inf, -math.inf, -1.0, 0.0, 1e300, -1e-300, None], ids=repr
)
@pytest.mark.parametrize("field", sorted(_FLOW_FIELDS))
@plan(1, 1)
def test_couette_rejects_bad_inputs_before_solving(field, bad):
    """Row `solve_couette`: a non-finite, negative, zero, out-of-range or `None` field raises
    `ValueError` naming it, before any Newton step (issue 15, item 1). A bad value that is valid
    for the field (`0` for `mu`, `1e300` for `wall_speed` or `rho_p`) must solve or raise, never
    report success with non-finite profiles."""
    from jaxbc.couette import CouetteFlow, Material, Wall, solve_couette

    count("couette_bad", 1)
    # a wall's physics is required (no default wall): mu = 0.3, e_w = 0.9, then the bad field
    parts = {"flow": {}, "material": {}, "wall": {"mu": 0.3, "e_w": 0.9}}
    parts[_FLOW_FIELDS[field]][field] = bad
    try:
        sol = solve_couette(
            CouetteFlow(**parts["flow"]),
            Material(**parts["material"]),
            Wall(**parts["wall"]),
            n_cells=16,
            throw=False,
        )
    except ValueError as err:
        assert field in str(err), str(err)
        return
    if bool(sol.converged):
        for name in ("u", "theta", "alpha"):
            assert np.all(np.isfinite(np.asarray(getattr(sol, name)))), (field, bad, name)


# ---------------------------------------------------------------------------------------------


def test_at_least_10000_hard_inputs_planned():
    """The properties of this file plan at least 10,000 generated hard or bad inputs in all
    (examples x inputs per example, over every parametrisation); each test asserts that it
    tried its own planned count, so the total holds whatever runs where (xdist)."""
    total = planned_total(globals())
    print(f"inputs planned: {total}")
    assert total >= 10_000, f"only {total} inputs planned"
