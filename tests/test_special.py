"""Our own special functions against mpmath, over their whole stated range and at its edges."""

import jax
import jax.numpy as jnp
import mpmath as mp
import numpy as np
import pytest

from jaxbc.special import ERFC_PIECES_RANGE, erf_over_x, erfc_pieces


@pytest.mark.parametrize("dtype,tol", [(jnp.float64, 5e-15), (jnp.float32, 5e-6)])
def test_erfc_pieces(dtype, tol):
    lo, hi = ERFC_PIECES_RANGE
    w = np.concatenate([np.linspace(lo, hi, 801), [lo, np.nextafter(hi, 0), 2.5]])
    w = w.astype(dtype)
    gauss, erfc = (np.asarray(a, np.float64) for a in erfc_pieces(jnp.asarray(w)))
    ref = np.array([float(mp.erfc(mp.mpf(float(x)))) for x in w])
    ref_g = np.array([float(mp.exp(-(mp.mpf(float(x)) ** 2))) for x in w])
    # the w^2 rounding inside exp sets the floor: relative error ~ w^2 eps
    assert np.max(np.abs(erfc / ref - 1)) < tol
    assert np.max(np.abs(gauss / ref_g - 1)) < tol


def test_erf_over_x_smooth_through_zero():
    x = np.array([0.0, 1e-12, 1e-4, 9.99e-4, 1e-3, 1.01e-3, 0.5, 3.0, 30.0])
    ref = [2 / float(mp.sqrt(mp.pi)) if v == 0 else float(mp.erf(v) / v) for v in x]
    np.testing.assert_allclose(erf_over_x(jnp.asarray(x)), ref, rtol=2e-16 * 8)
    g = jax.vmap(jax.grad(erf_over_x))(jnp.asarray(x))
    assert float(g[0]) == 0.0 and bool(jnp.all(jnp.isfinite(g)))
    # d/dx (erf x / x) = 2/sqrt(pi) e^-x^2 / x - erf(x)/x^2, at x = 0.5
    d = float(2 / mp.sqrt(mp.pi) * mp.exp(-0.25) / 0.5 - mp.erf(0.5) / 0.25)
    assert float(g[6]) == pytest.approx(d, rel=1e-14)
