"""jaxbc.fit: optax fitting, Eq. 44 refit."""

import jax
import jax.numpy as jnp
import mpmath as mp
import numpy as np
import optax
import pytest

from jaxbc.fit import fit, refit_eq44

SHORT = ((2.0, 100), (32.0, 100))


def test_fit_recovers_a_line_deterministically():
    k = np.linspace(0.1, 2.0, 50)
    target = 0.3 + 0.2 * k

    def model(r, k, p):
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
        lambda r, k, p: p * jnp.ones_like(r),
        jnp.asarray(0.05),
        r,
        k,
        method="exact",
        optimizer=optax.adam(1e-3),
        schedule=((2.0, 200),),
    )
    assert np.isfinite(res.loss_history).all()
    assert res.loss_history[-1] < res.loss_history[0]


def test_fit_rejects_bad_options():
    with pytest.raises(ValueError, match="loss"):
        fit(lambda r, k, p: p, 1.0, [1.0], [1.0], [1.0], loss="l1")
    with pytest.raises(ValueError, match="optax.GradientTransformation"):
        fit(lambda r, k, p: p, 1.0, [1.0], [1.0], [1.0], optimizer="sgd")


def test_fit_takes_any_optax_optimiser():
    # issue 27: the optimiser was a string ("lbfgs" | "adam"); now an optax transformation,
    # a chain included. A line x + 2 k: every optimiser reaches it (an exact fit).
    k = np.linspace(0.1, 2.0, 40)

    def model(r, k, p):
        return p[0] + p[1] * k

    # L-BFGS converges; Adam at a fixed step of 0.05 ends within a few steps' size
    for opt, rtol in (
        (optax.lbfgs(), 1e-8),
        (optax.chain(optax.clip(10.0), optax.adam(0.05)), 1e-2),
    ):
        res = fit(
            model, jnp.zeros(2), 0 * k, k, 1.0 + 2.0 * k, schedule=((2.0, 400),), optimizer=opt
        )
        np.testing.assert_allclose(res.params, [1.0, 2.0], rtol=rtol)


def test_fit_requires_float64():
    with jax.enable_x64(False):
        with pytest.raises(RuntimeError, match="float64"):
            fit(lambda r, k, p: p, 1.0, [1.0], [1.0], [1.0])


def test_refit_eq44_beats_the_paper():
    res = refit_eq44()
    paper, refit = res.errors["paper"], res.errors["refit"]
    assert len(res.coefficients) == 7
    # measured: paper 2.5e-2, refit 5.4e-3 (max rel. error of phi'_0 on 0.2 <= k <= 10)
    assert paper["phi0_max_rel"] == pytest.approx(0.0251, abs=5e-4)
    assert refit["phi0_max_rel"] < 6e-3 < paper["phi0_max_rel"]
    assert np.all(np.diff(res.loss_history[: res.stage_ends[0]]) <= 1e-15)
    # the monomial coefficients, evaluated independently (mpmath, 30 digits) on a grid offset
    # from the fitting points, give the error the table reports
    # (the sum written out: mpmath 1.4 deprecates polyval's descending order, once per call, and
    # 1.3 has no asc=; workdps: the precision is not left changed for later tests)
    with mp.workdps(30):
        coefficients = [mp.mpf(float(c)) for c in res.coefficients]
        ks = [mp.mpf(0.2) + (mp.mpf(10) - mp.mpf(0.2)) * j / 997 for j in range(998)]
        err = max(
            abs(
                mp.fsum(c * x**j for j, c in enumerate(coefficients))
                / (2 * mp.atan(x) / (7 * mp.pi))
                - 1
            )
            for x in ks
        )
    assert float(err) == pytest.approx(refit["phi0_max_rel"], rel=0.05)
