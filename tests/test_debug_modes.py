"""JAX's debugging modes and out-of-domain derivatives (issue 23 class 1, issue 24 item 1).

- `jax_debug_nans`: no public function creates a NaN on valid input, in any branch, eagerly
  or under `jit`, `grad` and `jax.hessian` (JAX raises `FloatingPointError` at the first
  primitive whose output holds a NaN).
- `jax.disable_jit`: the same values as the compiled call (the reference: the same call
  without it, whose values the rest of the suite checks against mpmath and limits).
- out of the domain: an eager `jax.grad`/`jax.jvp` raises the direct call's `ValueError`
  (its tracers' values are known); under `jit` the value and the derivative are NaN, never a
  plausible 0.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxbc

_MAT = dict(rho_p=2500.0, alpha_max=0.65)

#: One scalar argument each, at valid points that include the edges (r = 0, Theta = 0,
#: u_slip = 0 with spin, mu = 0, alpha = 0, k = 0).
VALID = {
    "specularity": (lambda m: jaxbc.specularity(0.5, 0.01, mu=m, e_w=0.9), [0.0, 0.3, 5.0]),
    "specularity_spin": (
        lambda m: jaxbc.specularity(0.5, 0.01, mu=m, e_w=0.9, d_p=1e-3, dudn=50.0),
        [0.0, 0.3],
    ),
    "specularity_times_slip_u0": (
        lambda m: jaxbc.specularity_times_slip(0.0, 0.01, mu=m, e_w=0.9, d_p=1e-3, dudn=50.0),
        [0.0, 0.3],
    ),
    "normalised_slip": (lambda t: jaxbc.normalised_slip(0.5, t), [0.0, 1e-300, 0.01]),
    "exact": (lambda r: jaxbc.effective_specularity(r, 0.5, method="exact"), [0.0, 2.0, 1e300]),
    "exact_k": (lambda k: jaxbc.effective_specularity(2.0, k, method="exact"), [0.0, 1e-300]),
    "quadrature": (lambda r: jaxbc.effective_specularity(r, 0.5, method="quadrature"), [0.0, 3.0]),
    "quadrature_wu_full": (
        lambda m: jaxbc.effective_specularity(0.5, law=jaxbc.WuEtAl(m, 0.9), kinematics="full"),
        [0.0, 0.3],
    ),
    "surrogate": (lambda r: jaxbc.effective_specularity(r, 0.5, method="surrogate"), [0.0, 3.0]),
    "fit": (lambda r: jaxbc.effective_specularity(r, 0.5, method="fit"), [0.0, 3.0]),
    "series": (lambda r: jaxbc.effective_specularity(r, 0.5, method="series"), [0.0, 3.0]),
    "wall_stress": (
        lambda m: jaxbc.collisional_wall_stress(0.5, 0.01, 0.3, mu=m, e_w=0.9, **_MAT),
        [0.0, 0.3],
    ),
    "wall_stress_theta0": (
        lambda u: jaxbc.collisional_wall_stress(u, 0.0, 0.3, mu=0.3, e_w=0.9, **_MAT),
        [0.0, 0.5],
    ),
    "wall_stress_alpha": (
        lambda a: jaxbc.collisional_wall_stress(0.5, 0.01, a, mu=0.3, e_w=0.9, **_MAT),
        [0.0, 0.3],
    ),
    "wall_dissipation": (
        lambda e: jaxbc.wall_dissipation(0.5, 0.01, 0.3, e_w=e, **_MAT),
        [0.0, 1.0],
    ),
    "bagnold_g0": (lambda a: jaxbc.bagnold_g0(a, 0.65), [0.0, 0.3]),
    "stress_ratio": (lambda r: jaxbc.stress_ratio(r, 0.05, 0.9), [0.0, 2.0]),
    "k_parameter": (lambda m: jaxbc.k_parameter(m, 0.9), [0.0, 0.3]),
    "phi0_eq44": (lambda k: jaxbc.phi0_eq44(k), [0.0, 0.1, 5.0]),
}


#: Where the true second derivative is infinite: the wall stress's in alpha at alpha = 0
#: (Bagnold's `d2 g0/d alpha2 ~ -alpha^(-5/3)`; docs/domain.md). `bagnold_g0` itself gives
#: that `-inf` (not NaN), so it is checked in every mode.
SINGULAR_CURVATURE = {("wall_stress_alpha", 0.0)}


@pytest.mark.parametrize("name", sorted(VALID))
def test_debug_nans_no_nan_created_on_valid_input(name):
    """Regression (class 1): with `jax_debug_nans` on, `specularity(0.5, 0.01, mu=0.3,
    e_w=0.9)` raised `FloatingPointError` (a NaN constant in an eager `jnp.where` of the slip
    ratio); so did every wall term taking `mu`/`e_w`, and their gradients."""
    f, points = VALID[name]
    # made once, not at each point: a fresh `jax.jit(jax.grad(f))` compiles again
    all_modes = [
        ("eager", f),
        ("jit", jax.jit(f)),
        ("grad", jax.grad(f)),
        ("jit-grad", jax.jit(jax.grad(f))),
        ("hessian", jax.hessian(f)),
    ]
    with jax.debug_nans(True):
        for x in points:
            x = jnp.float64(x)
            modes = all_modes
            if (name, float(x)) in SINGULAR_CURVATURE:
                modes = modes[:-1]
            for mode, g in modes:
                try:
                    out = g(x)
                except FloatingPointError as err:  # pragma: no cover - the failure reported
                    raise AssertionError(f"{name} {mode} at {float(x)}: {err}") from None
                # not NaN (an infinite derivative is the true one: g0 at alpha = 0)
                assert not np.any(np.isnan(np.asarray(out))), (name, mode, float(x), out)


@pytest.mark.parametrize("name", sorted(VALID))
def test_disable_jit_same_values(name):
    """Regression (class 7): under `jax.disable_jit()` every public function gives what the
    compiled call gives (value and gradient)."""
    f, points = VALID[name]
    x = jnp.float64(points[-1])
    want = (np.asarray(f(x)), np.asarray(jax.grad(f)(x)))
    with jax.disable_jit():
        got = (np.asarray(f(x)), np.asarray(jax.grad(f)(x)))
    for w, g in zip(want, got, strict=True):
        np.testing.assert_allclose(g, w, rtol=1e-13, atol=0)


#: (name, function of one argument, an out-of-domain value, the parameter named)
BAD = [
    ("mu", lambda m: jaxbc.specularity(0.5, 0.01, mu=m, e_w=0.9), -0.3, "mu"),
    ("e_w", lambda e: jaxbc.specularity(0.5, 0.01, mu=0.3, e_w=e), 1.9, "e_w"),
    ("theta", lambda t: jaxbc.specularity(0.5, t, mu=0.3, e_w=0.9), -0.01, "theta"),
    ("law_mu", lambda m: jaxbc.effective_specularity(0.5, law=jaxbc.RigidBody(m, 0.9)), -0.3, "mu"),
    ("k", lambda k: jaxbc.effective_specularity(0.5, k), -1.0, "k"),
    ("k_fit", lambda k: jaxbc.effective_specularity(0.5, k, method="fit"), 20.0, "k"),
    (
        "alpha",
        lambda a: jaxbc.collisional_wall_stress(0.5, 0.01, a, mu=0.3, e_w=0.9, **_MAT),
        0.7,
        "alpha",
    ),
    ("e_w_diss", lambda e: jaxbc.wall_dissipation(0.5, 0.01, 0.3, e_w=e, **_MAT), 1.5, "e_w"),
    ("nu", lambda n: jaxbc.effective_specularity(0.5, law=jaxbc.WuEtAl(0.3, 0.9, nu=n)), 0.9, "nu"),
    ("g0_alpha", lambda a: jaxbc.bagnold_g0(a, 0.65), -0.1, "alpha"),
]


@pytest.mark.parametrize("name,f,bad,param", BAD, ids=[b[0] for b in BAD])
def test_out_of_domain_eager_grad_raises(name, f, bad, param):
    """Regression (issue 24, item 1): `jax.grad` of an out-of-range input returned 0.0 and
    `jax.jvp` gave `(nan, 0.)`: eagerly the tracers' values are known, so both raise the
    direct call's `ValueError`, naming the parameter."""
    for call in (
        lambda: f(bad),
        lambda: jax.grad(f)(bad),
        lambda: jax.jvp(f, (bad,), (1.0,)),
        lambda: jax.hessian(f)(bad),
    ):
        with pytest.raises(ValueError, match=param):
            call()


@pytest.mark.parametrize("name,f,bad,param", BAD, ids=[b[0] for b in BAD])
def test_out_of_domain_under_jit_nan_value_and_derivatives(name, f, bad, param):
    """Regression (issue 24, item 1): under `jit` an out-of-range input gives a NaN value
    with NaN first and second derivatives, never 0 (an optax fit that leaves the domain sees
    NaN, not a stalled zero gradient)."""
    x = jnp.float64(bad)
    value, tangent = jax.jit(lambda x: jax.jvp(f, (x,), (jnp.ones_like(x),)))(x)
    assert np.isnan(value) and np.isnan(tangent), (name, value, tangent)
    assert np.isnan(jax.jit(jax.grad(f))(x)), name
    assert np.isnan(jax.jit(jax.hessian(f))(x)), name
    both = jax.jit(jax.vmap(jax.grad(f)))(jnp.array([bad, VALID_POINT[param]]))
    assert np.isnan(both[0]) and np.isfinite(both[1]), (name, both)


#: A valid value of each parameter (for the valid member of a batch beside the bad one).
VALID_POINT = {"mu": 0.3, "e_w": 0.9, "theta": 0.01, "k": 0.5, "alpha": 0.3, "nu": 0.3}
