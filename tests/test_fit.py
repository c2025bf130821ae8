"""jaxbc.fit: optax fitting, Eq. 44 refit."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbc.correlations import EQ44_COEFFICIENTS
from jaxbc.fit import fit, refit_eq44

SHORT = ((2.0, 100), (32.0, 100))


def test_fit_recovers_a_line_deterministically():
    k = np.linspace(0.1, 2.0, 50)
    target = 0.3 + 0.2 * k

    def model(p, r, k):
        return p[0] + p[1] * k

    a = fit(model, jnp.zeros(2) + 0.1, 0 * k, k, target, schedule=SHORT)
    b = fit(model, jnp.zeros(2) + 0.1, 0 * k, k, target, schedule=SHORT)
    np.testing.assert_allclose(a.params, [0.3, 0.2], rtol=1e-8)
    assert a.max_rel_error < 1e-8
    np.testing.assert_array_equal(a.params, b.params)
    assert len(a.loss_history) == 200 and a.stage_ends == (100, 200)


def test_fit_adam_and_targets_from_a_method():
    r = np.linspace(0.0, 1.0, 20)
    k = np.full_like(r, 0.5)
    res = fit(
        lambda p, r, k: p * jnp.ones_like(r),
        jnp.asarray(0.05),
        r,
        k,
        method="exact",
        optimizer="adam",
        learning_rate=1e-3,
        schedule=((2.0, 200),),
    )
    assert np.isfinite(res.loss_history).all()
    assert res.loss_history[-1] < res.loss_history[0]


def test_fit_rejects_bad_options():
    with pytest.raises(ValueError, match="loss"):
        fit(lambda p, r, k: p, 1.0, [1.0], [1.0], [1.0], loss="l1")
    with pytest.raises(ValueError, match="optimizer"):
        fit(lambda p, r, k: p, 1.0, [1.0], [1.0], [1.0], optimizer="sgd")


def test_fit_requires_float64():
    with jax.enable_x64(False):
        with pytest.raises(RuntimeError, match="float64"):
            fit(lambda p, r, k: p, 1.0, [1.0], [1.0], [1.0])


def test_refit_eq44_beats_the_paper():
    res = refit_eq44()
    paper, refit = res.errors["paper"], res.errors["refit"]
    assert len(res.coefficients) == 7
    # measured: paper 2.5e-2, refit 5.4e-3 (max rel. error of phi'_0 on 0.2 <= k <= 10)
    assert paper["phi0_max_rel"] == pytest.approx(0.0251, abs=5e-4)
    assert refit["phi0_max_rel"] < 6e-3 < paper["phi0_max_rel"]
    assert np.all(np.diff(res.loss_history[: res.stage_ends[0]]) <= 1e-15)
    # monomial form reproduces the Chebyshev fit
    k = np.linspace(0.2, 10, 7)
    poly = np.polynomial.polynomial.polyval(k, res.coefficients)
    exact = 2 * np.arctan(k) / (7 * np.pi)
    assert np.max(np.abs(poly / exact - 1)) < 6e-3
    assert tuple(EQ44_COEFFICIENTS) != res.coefficients
