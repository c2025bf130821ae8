"""Issue 23, class 3: the law of Wu et al. on its stated domain of `nu` (Eq. 21–23).

`0 <= nu <= 1/2` (isotropic elastic solids: `kappa` in `[2/3, 1]`, `psi_crit` in `[5.5, 6]`).
References: the integral definition of `phi'` (docs/model.md) in mpmath, Monte Carlo with its
error bar, and numbers derived on paper from Eq. 21–23. Outside the domain: `ValueError` naming
`nu` eagerly (an eager `grad` too), NaN under `jit`. The surrogate, fitted at `nu = 0.3` only,
refuses any other `nu`.
"""

import functools

import jax
import jax.numpy as jnp
import mpmath as mp
import numpy as np
import pytest

import jaxbc
from jaxbc import WuEtAl
from jaxbc.methods import MonteCarlo, Surrogate

C1, C2, C3 = 0.094, 0.0563, -0.0074  # Eq. 21
NU_LO, NU_HI = 0.0, 0.5
BAD_NU = [-0.01, 0.5 + 1e-9, 0.6, 0.9, 12 / 13, 0.95, 1.0, 1.5]


def psi_crit_paper(nu):
    """Eq. 22–23 in plain floats."""
    kappa = 2 * (1 - nu) / (2 - nu)
    return (7 * kappa - 1) / kappa


def cubic(p):
    return ((C3 * p + C2) * p + C1) * p


def _moment(j, lo, hi):
    """`int_lo^hi x^j N(x) dx` by the recursion `I_j = lo^(j-1) N(lo) - hi^(j-1) N(hi) +
    (j-1) I_(j-2)` (integration by parts; `I_0` a difference of `P`, `I_1` of `N`)."""
    npdf = lambda x: mp.exp(-x * x / 2) / mp.sqrt(2 * mp.pi)  # noqa: E731
    if j == 0:
        return mp.ncdf(hi) - mp.ncdf(lo)
    if j == 1:
        return npdf(lo) - npdf(hi)
    return lo ** (j - 1) * npdf(lo) - hi ** (j - 1) * npdf(hi) + (j - 1) * _moment(j - 2, lo, hi)


def _shifted_moment(j, b, s):
    """`int_0^b w^j N(w - s) dw = sum_i C(j, i) s^(j-i) int_(-s)^(b-s) x^i N(x) dx`."""
    return mp.fsum(mp.binomial(j, i) * s ** (j - i) * _moment(i, -s, b - s) for i in range(j + 1))


def _inner_mean(v, a, pc):
    """`M(v, a) = int_0^inf a g(7w/a) [N(w-v) - N(w+v)] dw` (docs/model.md, planar): the
    cubic of Eq. 21 below `b = a psi_crit/7`, `g = 1` beyond (`a [P(b+v) - P(b-v)]`)."""
    if a == 0:
        return mp.mpf(0)
    b = a * pc / 7
    # the moments of w^j over [0, b] cancel to b^(j+1): carry the digits lost for small b
    with mp.extraprec(max(0, int(-3 * mp.log(b, 2))) + 10):
        return _inner_mean_at(v, a, b)


def _inner_mean_at(v, a, b):
    c = [mp.mpf("0.094"), mp.mpf("0.0563"), mp.mpf("-0.0074")]
    poly = mp.fsum(
        c[j - 1] * 7**j * a ** (1 - j) * (_shifted_moment(j, b, v) - _shifted_moment(j, b, -v))
        for j in (1, 2, 3)
    )
    return poly + a * (mp.ncdf(b + v) - mp.ncdf(b - v))


@functools.cache
def wu_planar_mpmath(r, k, nu, dps=20):
    """`phi'(r, k)` of Wu et al., planar step, from its definition (docs/model.md):
    `(2/7)(1/v) int_0^inf N(t) M(v, k t) dt` with the inner mean :func:`_inner_mean` (exact
    Gaussian moments), the outer integral by mpmath's tanh-sinh quadrature."""
    with mp.workdps(dps):
        r, k, nu = mp.mpf(r), mp.mpf(k), mp.mpf(nu)
        kappa = 2 * (1 - nu) / (2 - nu)
        pc = (7 * kappa - 1) / kappa
        v = mp.sqrt(3) * r
        npdf = lambda x: mp.exp(-x * x / 2) / mp.sqrt(2 * mp.pi)  # noqa: E731
        outer = mp.quad(lambda t: npdf(t) * _inner_mean(v, k * t, pc), [0, 1, 3, mp.inf])
        return float(2 / mp.mpf(7) * outer / v)


def test_3_reference_inner_mean_vs_direct_quadrature():
    """The moments of the reference against mpmath's quadrature of the inner integral."""
    npdf = lambda x: mp.exp(-x * x / 2) / mp.sqrt(2 * mp.pi)  # noqa: E731
    with mp.workdps(25):
        for v, a, nu in ((0.3, 0.7, 0.0), (1.7, 2.5, 0.5), (3.0, 12.0, 0.3), (0.5, 1e-9, 0.5)):
            v, a, nu = mp.mpf(v), mp.mpf(a), mp.mpf(nu)
            pc = 7 - (2 - nu) / (2 * (1 - nu))  # Eq. 22-23 rearranged

            def f(w, v=v, a=a, pc=pc):
                p = 7 * w / a
                g = (-mp.mpf("0.0074") * p + mp.mpf("0.0563")) * p * p + mp.mpf("0.094") * p
                return a * (g if p < pc else 1) * (npdf(w - v) - npdf(w + v))

            direct = mp.quad(f, [0, a * pc / 7, mp.inf])
            assert abs(_inner_mean(v, a, pc) - direct) <= mp.mpf(10) ** -20 * abs(direct)


# r, k spread over the regimes: mostly sticking (large k, small r), mixed, mostly sliding
POINTS = [(0.2, 8.0), (0.5, 1.995), (1.0, 0.5), (3.0, 2.0)]


@pytest.mark.parametrize("nu", [NU_LO, 0.3, NU_HI])
@pytest.mark.parametrize("r,k", POINTS)
def test_3_wu_quadrature_at_the_ends_of_the_nu_domain_vs_mpmath(r, k, nu):
    """Quadrature (stated 3.2e-12 at its default nodes) at `nu = 0`, 0.3, 1/2 against the
    definition integrated in mpmath (`1e-10` relative: mpmath at 20 digits)."""
    ref = wu_planar_mpmath(r, k, nu)
    law = WuEtAl(k / (3.5 * 1.9), 0.9, nu=nu)
    got = float(jaxbc.effective_specularity(r, law=law, method="quadrature"))
    assert got == pytest.approx(ref, rel=1e-10)


def test_3_wu_quadrature_at_nu_half_vs_monte_carlo():
    """The issue's wall (`mu = 0.3`, `e_w = 0.9`, `r = 0.5`) at the end `nu = 1/2`, within 5
    standard errors of a Monte Carlo estimate of the collisions themselves."""
    law = WuEtAl(0.3, 0.9, nu=NU_HI)
    est, se = MonteCarlo(jax.random.key(23), n_samples=2_000_000).estimate(0.5, law=law)
    got = float(jaxbc.effective_specularity(0.5, law=law))
    assert abs(got - float(est)) <= 5 * float(se), (got, float(est), float(se))


@pytest.mark.parametrize("nu", [NU_LO, 0.2837944883823263, 0.3, NU_HI])
def test_3_wu_impulse_ratio_in_unit_interval_and_its_jump(nu):
    """On the domain `g` stays in `[0, 1]`, `psi_crit` in `[5.5, 6]`, and the jump at
    `psi_crit` is `1 - cubic(psi_crit)`, between 0.47% and 1.11% (paper numbers of Eq. 21–23);
    `g` is increasing up to the cubic's maximum at `psi = 5.802`."""
    law = WuEtAl(0.3, 0.9, nu=nu)
    pc = psi_crit_paper(nu)
    assert float(law.psi_crit) == pytest.approx(pc, rel=1e-14)
    assert 5.5 - 1e-12 <= pc <= 6.0
    psi = np.linspace(0.0, 12.0, 4801)
    g = np.asarray(law.g(psi))
    assert np.all((g >= 0) & (g <= 1))
    np.testing.assert_allclose(g[psi < pc], cubic(psi[psi < pc]), rtol=1e-13, atol=0)
    assert np.all(g[psi >= pc] == 1.0)
    jump = 1.0 - cubic(pc)
    assert 0.0046 <= jump <= 0.0112
    rising = psi <= min(pc, 5.8018)
    assert np.all(np.diff(g[rising]) > 0)


@pytest.mark.parametrize("nu", [NU_LO, NU_HI])
def test_3_wu_finite_and_within_the_bound_over_r_and_k(nu):
    """At both ends of the domain `phi'` is finite, `>= 0`, below the law's stated bound
    (0.2011, the vertex of `g/psi`; beyond `psi_crit`, `g/psi = 1/psi <= 1/5.5`), even in
    `r`, 0 at `r = inf` and the no-sliding limit 0.094 at `k = inf`, eagerly and under `jit`."""
    bound = C1 - C2 * C2 / (4 * C3)  # vertex of g/psi = c1 + c2 psi + c3 psi^2 (Eq. 21)
    assert WuEtAl(1.0, 1.0, nu=nu).phi_prime_bound == pytest.approx(bound, rel=1e-14)
    assert 1.0 / psi_crit_paper(nu) < bound
    r = np.array([0.0, 1e-8, 0.1, 0.5, 1.0, 3.0, 30.0])
    k = np.array([0.0, 1e-6, 0.1, 1.0, 3.8, 5.0, 50.0, 1e4])
    rr, kk = (a.ravel() for a in np.meshgrid(r, k, indexing="ij"))

    def phi(r_, mu_):
        return jaxbc.effective_specularity(r_, law=WuEtAl(mu_, 1.0, nu=nu))

    for out in (phi(rr, kk / 7), jax.jit(phi)(rr, kk / 7), phi(-rr, kk / 7)):
        out = np.asarray(out)
        assert np.all(np.isfinite(out))
        assert np.all((out >= 0) & (out <= bound))
    np.testing.assert_allclose(phi(-rr, kk / 7), phi(rr, kk / 7), rtol=1e-14, atol=0)
    assert float(phi(np.inf, 1.0)) == 0.0
    assert float(phi(0.5, np.inf)) == pytest.approx(C1, rel=1e-14)


@pytest.mark.parametrize("nu", BAD_NU)
def test_3_wu_nu_outside_the_domain_refused(nu):
    """Concrete, and as an eager `grad`'s tracer: `ValueError` naming `nu` and `[0, 0.5]`."""
    with pytest.raises(ValueError, match=r"nu must lie in \[0, 0.5\]"):
        WuEtAl(0.3, 0.9, nu=nu)
    with pytest.raises(ValueError, match=r"nu must lie in \[0, 0.5\]"):
        jax.grad(lambda n: jaxbc.effective_specularity(0.5, law=WuEtAl(0.3, 0.9, nu=n)))(nu)
    with pytest.raises(ValueError, match="nu"):
        WuEtAl(0.3, 0.9, nu=np.array([0.3, nu]))


def test_3_wu_nu_outside_the_domain_nan_under_jit():
    """Under `jit`/`vmap` out-of-domain entries give NaN, the others their eager value; a
    pytree rebuilt with a bad `nu` (no constructor) gives NaN too, never a plausible number."""

    def phi(nu):
        return jaxbc.effective_specularity(0.5, law=WuEtAl(0.3, 0.9, nu=nu))

    nus = jnp.asarray([0.0, 0.3, 0.5, *BAD_NU, jnp.nan])
    out = np.asarray(jax.jit(jax.vmap(phi))(nus))
    good = (nus >= 0) & (nus <= 0.5)
    assert np.all(np.isnan(out[~good]))
    np.testing.assert_allclose(out[good], [float(phi(float(n))) for n in nus[good]], rtol=1e-14)
    law = WuEtAl(0.3, 0.9)
    for nu in (0.95, -0.5):
        bad = jax.tree_util.tree_unflatten(
            jax.tree_util.tree_structure(law), [law.mu, law.e_w, jnp.asarray(nu)]
        )
        assert np.isnan(float(bad.psi_crit)) and np.isnan(float(bad.g(1.0)))
        assert np.isnan(float(jaxbc.effective_specularity(0.5, law=bad)))


def wu_planar_dnu_mpmath(r, k, nu, dps=20):
    """`d phi'/d nu` of the reference: `nu` moves only the break `b = a psi_crit/7` of the
    inner mean, where `g` jumps from `cubic(psi_crit)` to 1, so `dM/d psi_crit = (a^2/7)
    (cubic(psi_crit) - 1) [N(b-v) - N(b+v)]`, and `d psi_crit/d nu = -1/(2 (1-nu)^2)`
    (Eq. 22–23); the outer integral by tanh-sinh quadrature."""
    with mp.workdps(dps):
        r, k, nu = mp.mpf(r), mp.mpf(k), mp.mpf(nu)
        pc = 7 - (2 - nu) / (2 * (1 - nu))
        jump = ((mp.mpf("-0.0074") * pc + mp.mpf("0.0563")) * pc + mp.mpf("0.094")) * pc - 1
        v = mp.sqrt(3) * r
        npdf = lambda x: mp.exp(-x * x / 2) / mp.sqrt(2 * mp.pi)  # noqa: E731

        def dm(t):
            a = k * t
            b = a * pc / 7
            return npdf(t) * a * a / 7 * jump * (npdf(b - v) - npdf(b + v))

        dphi_dpc = 2 / mp.mpf(7) * mp.quad(dm, [0, 1, 3, mp.inf]) / v
        return float(dphi_dpc * (-1 / (2 * (1 - nu) ** 2)))


@pytest.mark.parametrize("nu", [NU_LO, 0.3, NU_HI])
def test_3_wu_gradient_in_nu_at_the_ends(nu):
    """`d phi'/d nu` (eager `grad`) at the ends of the domain against the derivative of the
    definition (:func:`wu_planar_dnu_mpmath`)."""
    r, mu = 0.5, 0.3
    ref = wu_planar_dnu_mpmath(r, 3.5 * mu * 1.9, nu)
    got = jax.grad(lambda n: jaxbc.effective_specularity(r, law=WuEtAl(mu, 0.9, nu=n)))(nu)
    assert float(got) == pytest.approx(ref, rel=1e-8)


@pytest.mark.parametrize("nu", [0.0, 0.29, 0.31, 0.5])
def test_3_surrogate_refuses_nu_it_was_not_fitted_for(nu):
    """Fitted at `nu = 0.3` only: another `nu` is refused eagerly (an eager `grad` too),
    naming `nu` and pointing to the quadrature or a wall model; NaN under `jit`."""
    law = WuEtAl(0.3, 0.9, nu=nu)
    with pytest.raises(ValueError, match=r"nu must be 0.3 for method 'surrogate'.*quadrature"):
        jaxbc.effective_specularity(0.5, law=law, method="surrogate")
    with pytest.raises(ValueError, match="nu must be 0.3"):
        Surrogate()(0.5, law=law)

    def phi(n):
        return jaxbc.effective_specularity(0.5, law=WuEtAl(0.3, 0.9, nu=n), method="surrogate")

    with pytest.raises(ValueError, match="nu must be 0.3"):
        jax.grad(phi)(nu)
    assert np.isnan(float(jax.jit(phi)(nu)))


def test_3_surrogate_keeps_nu_point_three():
    """`nu = 0.3` (float64 or float32, by name too) is the fitted law: within the stated
    9.9e-4 of the mpmath definition, and finite under `jit`."""
    ref = wu_planar_mpmath(0.5, 3.5 * 0.3 * 1.9, 0.3)
    for nu in (0.3, np.float32(0.3), jnp.asarray(0.3, jnp.float32)):
        got = float(
            jaxbc.effective_specularity(0.5, law=WuEtAl(0.3, 0.9, nu=nu), method="surrogate")
        )
        assert got == pytest.approx(ref, rel=9.9e-4)
    got = float(jaxbc.effective_specularity(0.5, 3.5 * 0.3 * 1.9, law="wu", method="surrogate"))
    assert got == pytest.approx(ref, rel=9.9e-4)
    jitted = jax.jit(
        lambda n: jaxbc.effective_specularity(0.5, law=WuEtAl(0.3, 0.9, nu=n), method="surrogate")
    )
    assert float(jitted(0.3)) == pytest.approx(ref, rel=9.9e-4)


@pytest.mark.parametrize("nu", [NU_LO, NU_HI])
def test_3_wu_float32_at_the_ends(nu):
    """float32 in, float32 out, within 1e-5 of the mpmath definition at both ends."""
    r, mu = np.float32(0.5), np.float32(0.3)
    law = WuEtAl(mu, np.float32(0.9), nu=np.float32(nu))
    got = jaxbc.effective_specularity(r, law=law)
    assert got.dtype == jnp.float32
    ref = wu_planar_mpmath(
        0.5, 3.5 * float(mu) * (1 + float(np.float32(0.9))), float(np.float32(nu))
    )
    assert float(got) == pytest.approx(ref, rel=1e-5)
