"""The paper's working expressions: Eq. 43/44 as MFiX evaluates them, Eq. 42/A5 as printed."""

import math

import mpmath as mp
import numpy as np
import pytest

import jaxbc
from jaxbc.correlations import phi0_eq44, phi_prime_fit, phi_prime_series

MFIX_COEFFS = [
    -0.0012596340709032689,
    0.10645510095633175,
    -0.04281476447854031,
    0.009759402181229842,
    -0.0012508257938705263,
    0.00008369829630479206,
    -0.000002269550565981776,
]


def mfix_phip0(k):
    """MFiX's phip0 (input checks): 2k/(7 pi) for k <= 0.2, Eq. 44 otherwise."""
    if k <= 0.2:
        return 0.09094568176225006 * k
    return sum(c * k**i for i, c in enumerate(MFIX_COEFFS))


def mfix_phip_jj(uslip, g_theta, k4phi, phip0):
    """Line-by-line transcription of MFiX's PHIP_JJ (Fortran, double precision)."""
    r4phi = uslip / math.sqrt(3.0 * g_theta)
    if r4phi <= 4.0 * k4phi / 7.0 / math.sqrt(6.0 * math.pi) / phip0:
        return -7.0 * math.sqrt(6.0 * math.pi) * phip0**2 / 8.0 / k4phi * r4phi + phip0
    return 2.0 / 7.0 * k4phi / r4phi / math.sqrt(6.0 * math.pi)


@pytest.mark.parametrize("mu,e_w", [(0.05, 0.9), (0.1, 0.5), (0.3, 0.9), (0.5, 1.0), (1.0, 0.7)])
def test_fit_agrees_with_mfix_phip_jj(mu, e_w):
    k = 3.5 * mu * (1 + e_w)
    theta = 0.01
    for uslip in [1e-6, 0.01, 0.05, 0.1, 0.17, 0.3, 1.0, 10.0]:
        ref = mfix_phip_jj(uslip, theta, k, mfix_phip0(k))
        r = uslip / math.sqrt(3 * theta)
        got = float(jaxbc.effective_specularity(r, k, method="fit"))
        # Rounding: Eq. 44's sum has condition number ~50 near k = 6 (Horner vs monomials).
        assert got == pytest.approx(ref, rel=1e-14, abs=1e-300)
        got_phi = float(jaxbc.specularity(uslip, theta, mu=mu, e_w=e_w, method="fit"))
        assert got_phi == pytest.approx(ref, rel=1e-14)


def test_fit_user_phi0_and_even():
    assert float(phi_prime_fit(0.0, 2.0, phi0=0.05)) == 0.05
    assert float(phi_prime_fit(-0.4, 2.0)) == float(phi_prime_fit(0.4, 2.0))
    assert float(jaxbc.effective_specularity(0.2, 2.0, method="fit", phi0=0.05)) == pytest.approx(
        mfix_phip_jj(0.2 * math.sqrt(0.03), 0.01, 2.0, 0.05), rel=1e-15
    )


def test_eq44_coefficients_and_branch():
    k = np.array([0.05, 0.2, 0.21, 1.0, 5.0, 9.9])
    np.testing.assert_allclose(phi0_eq44(k), [mfix_phip0(x) for x in k], rtol=1e-14)  # rounding
    assert jaxbc.EQ44_COEFFICIENTS == tuple(MFIX_COEFFS)


def eq_a5_printed(r, k):
    """Eq. A5 exactly as printed, in 40-digit arithmetic (r > 0)."""
    with mp.workdps(40):
        r, k = mp.mpf(r), mp.mpf(k)
        s = mp.sqrt(1 + k * k)
        brace = 2 * mp.exp(-3 * r**2 / 2) * k * mp.sqrt(3 * mp.pi) * r * (
            15 + 5 * k**2 * (-4 + 3 * r**2) + 3 * k**4 * (6 - 11 * r**2 + 3 * r**4)
        ) + 15 * mp.sqrt(2) * mp.pi * (
            mp.erf(mp.sqrt(mp.mpf(3) / 2) * r) * k
            - mp.exp(-3 * r**2 / (2 + 2 * k**2)) * mp.erf(mp.sqrt(mp.mpf(3) / 2) * k * r / s) / s
        )
        return float(brace / (105 * mp.sqrt(3) * mp.pi**1.5 * r))


@pytest.mark.parametrize("k", [0.1, 0.5, 0.8, 0.95, 2.0])
def test_series_is_eq_a5_as_printed(k):
    for r in [1e-6, 1e-3, 0.1, 0.5, 1.0, 3.0, 10.0]:
        assert float(phi_prime_series(r, k)) == pytest.approx(eq_a5_printed(r, k), rel=1e-13)
    # r = 0 is the limit, not 0/0, and continuous.
    assert float(phi_prime_series(0.0, k)) == pytest.approx(eq_a5_printed(1e-9, k), rel=1e-12)


def test_series_error_grows_with_k():
    """Eq. A5 is a small-k series: accurate at k = 0.1, off near k = 1 (Fig. A1)."""
    r = np.linspace(0, 3, 31)
    err = {
        k: np.max(
            np.abs(np.asarray(phi_prime_series(r, k) / jaxbc.exact.phi_prime_exact(r, k)) - 1)
        )
        for k in (0.1, 0.5, 0.95)
    }
    assert err[0.1] < 1e-3 < err[0.5] < err[0.95]
