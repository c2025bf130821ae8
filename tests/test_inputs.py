"""Bad input gets a clear error (eager) or NaN (under jit), and no option is silently ignored."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxbc
from jaxbc import RigidBody, WuEtAl
from jaxbc.methods import Fit, Quadrature

WALL = dict(rho_p=2500.0, alpha_max=0.65)


# ---- correlations outside their stated range (the paper's Eq. 42-44)


@pytest.mark.parametrize(
    "method,k,instead",
    [("fit", 20.0, "'exact'"), ("fit", 100.0, "'exact'"), ("series", 1.5, "'exact'")],
)
def test_correlation_outside_its_range_raises_naming_range_and_alternative(method, k, instead):
    # before: fit gave phi'(0, 20) = -14.47 and -1.5e6 at k = 100; series 447 for k > 1
    with pytest.raises(ValueError, match=rf"k must lie in \[0, .*method '{method}'.*{instead}"):
        jaxbc.effective_specularity(0.0, k, method=method)
    traced = jax.jit(lambda kk: jaxbc.effective_specularity(0.0, kk, method=method))(k)
    assert np.isnan(float(traced))


def test_wu_surrogate_outside_its_fitted_range():
    with pytest.raises(ValueError, match=r"\[0, 10\].*surrogate.*'quadrature'"):
        jaxbc.effective_specularity(0.5, 50.0, law="wu", method="surrogate")


def test_fit_with_phi0_takes_any_k_and_stays_in_bounds():
    r = jnp.linspace(0.0, 50.0, 101)
    for k in (0.5, 20.0, 1e3):
        phi0 = 2 * np.arctan(k) / (7 * np.pi)  # docs/model.md, exact phi'(0, k)
        v = np.asarray(jaxbc.effective_specularity(r, k, method=Fit(phi0=phi0)))
        assert np.all((v > 0) & (v <= phi0 * (1 + 1e-15)))
    with pytest.raises(ValueError, match=r"phi0 must lie in \[0, 0.142857\]"):
        Fit(phi0=0.2)


def test_fit_phi0_out_of_range_in_a_rebuilt_or_traced_tree_gives_nan():
    # only the constructor raises; a tree JAX rebuilds (tree_map) or a traced phi0 outside
    # [0, 1/7] gives NaN, never Eq. 43 with that phi0 (phi'(0) = 0.5 > 1/7, the bound)
    fit = jax.tree_util.tree_map(lambda p: 0.5, Fit(phi0=0.1))
    assert np.all(np.isnan(np.asarray(jaxbc.effective_specularity([0.0, 2.0], 1.0, method=fit))))
    run = jax.jit(lambda p: jaxbc.effective_specularity(0.0, 1.0, method=Fit(phi0=p)))
    assert np.isnan(float(run(-0.01))) and np.isnan(float(run(0.2)))
    assert float(run(1 / 7)) == pytest.approx(1 / 7, rel=1e-15)  # Eq. 43 at r = 0: phi0


# ---- conflicting inputs


def test_k_with_a_law_instance_conflicts():
    # before: effective_specularity(0.5, 5.0, law=RigidBody(0.3, 0.9)) ignored the law's k
    with pytest.raises(ValueError, match="k conflicts with law=RigidBody"):
        jaxbc.effective_specularity(0.5, 5.0, law=RigidBody(0.3, 0.9))
    with pytest.raises(ValueError, match="k is required when law is given by name"):
        jaxbc.effective_specularity(0.5, law="wu")


def test_options_the_method_does_not_take_conflict():
    # before: method="exact", nodes=16, phi0=0.01 ignored both options
    with pytest.raises(ValueError, match="nodes= is an option of method='quadrature' only"):
        jaxbc.effective_specularity(0.5, 2.0, method="exact", nodes=16, phi0=0.01)
    with pytest.raises(ValueError, match="phi0= is an option of method='fit' only"):
        jaxbc.effective_specularity(0.5, 2.0, method="exact", phi0=0.01)
    with pytest.raises(ValueError, match=r"which picks 'exact' here"):
        jaxbc.effective_specularity(0.5, 2.0, nodes=32)
    with pytest.raises(ValueError, match="pass the option to the method object"):
        jaxbc.effective_specularity(0.5, 2.0, method=Quadrature(), nodes=32)
    # the option given by name is used: a different rule, a different (close) value
    a = float(jaxbc.effective_specularity(2.2, 0.5, law="wu", kinematics="full", nodes=16))
    b = float(jaxbc.effective_specularity(2.2, 0.5, law="wu", kinematics="full", nodes=32))
    assert a != b and a == pytest.approx(b, rel=1e-4)  # 16 nodes: 1.4e-5 here


def test_wall_parameters_with_a_law_instance_conflict():
    # before: specularity(..., mu=0.3, e_w=0.9, law=WuEtAl(0.5, 0.8)) ignored the law's values
    with pytest.raises(ValueError, match="mu and e_w conflict with law=WuEtAl"):
        jaxbc.specularity(0.5, 0.1, mu=0.3, e_w=0.9, law=WuEtAl(0.5, 0.8))
    with pytest.raises(ValueError, match="e_w conflict"):
        jaxbc.specularity(0.5, 0.1, e_w=0.9, law=WuEtAl(0.5, 0.8))
    a = jaxbc.specularity(0.5, 0.1, law=WuEtAl(0.5, 0.8))
    b = jaxbc.specularity(0.5, 0.1, mu=0.5, e_w=0.8, law="wu")
    assert float(a) == pytest.approx(float(b), rel=1e-15)
    with pytest.raises(ValueError, match="phi is a constant specularity coefficient: mu"):
        jaxbc.collisional_wall_stress(0.5, 0.1, 0.3, phi=0.2, mu=0.3, e_w=0.9, **WALL)
    with pytest.raises(ValueError, match="e_w conflicts with law=WuEtAl"):
        jaxbc.granular_energy_flux(0.5, 0.1, 0.3, e_w=0.9, law=WuEtAl(0.5, 0.8), **WALL)


def test_unknown_method_and_unsupported_combination():
    with pytest.raises(ValueError, match=r"unknown method 'exakt'; choose one of \['auto'"):
        jaxbc.effective_specularity(0.5, 2.0, method="exakt")
    with pytest.raises(ValueError, match=r"Available here: \['quadrature'\]"):
        jaxbc.effective_specularity(0.5, 2.0, law="wu", kinematics="full", method="surrogate")
    with pytest.raises(ValueError, match="unknown kinematics 'plane'"):
        jaxbc.effective_specularity(0.5, 2.0, kinematics="plane")
    with pytest.raises(ValueError, match="unknown law 'stiff'"):
        jaxbc.effective_specularity(0.5, 2.0, law="stiff")


# ---- non-numeric input and documented domains


@pytest.mark.parametrize(
    "call,name",
    [
        (lambda: jaxbc.specularity("0.5", 0.1, mu=0.3, e_w=0.9), "u_slip"),
        (lambda: jaxbc.specularity(0.5, "0.1", mu=0.3, e_w=0.9), "theta"),
        (lambda: jaxbc.specularity(0.5, 0.1, mu="0.3", e_w=0.9), "mu"),
        (lambda: jaxbc.effective_specularity("0.5", 2.0), "r"),
        (lambda: jaxbc.effective_specularity(0.5, "2"), "k"),
        (lambda: RigidBody("0.3", 0.9), "mu"),
    ],
)
def test_strings_are_refused_naming_the_parameter(call, name):
    with pytest.raises(ValueError, match=rf"^{name} must be a real number"):
        call()


def test_alpha_at_or_above_packing_and_negative_density():
    # before: alpha >= alpha_max gave -219 and rho_p < 0 a negative stress
    with pytest.raises(ValueError, match=r"alpha / alpha_max must lie in \[0, 1\); got 1.0"):
        jaxbc.collisional_wall_stress(0.5, 0.1, 0.65, phi=0.2, **WALL)
    with pytest.raises(ValueError, match=r"alpha / alpha_max must lie in \[0, 1\)"):
        jaxbc.wall_dissipation(0.5, 0.1, 0.7, e_w=0.9, **WALL)
    with pytest.raises(ValueError, match=r"rho_p must lie in \(0, inf\]; got -2500.0"):
        jaxbc.collisional_wall_stress(0.5, 0.1, 0.3, phi=0.2, rho_p=-2500.0, alpha_max=0.65)
    with pytest.raises(ValueError, match=r"phi must lie in \[0, 1\]"):
        jaxbc.collisional_wall_stress(0.5, 0.1, 0.3, phi=1.5, **WALL)
    f = jax.jit(lambda a: jaxbc.collisional_wall_stress(0.5, 0.1, a, phi=0.2, **WALL))
    assert np.isnan(float(f(0.7))) and np.isfinite(float(f(0.3)))
    g = jax.jit(
        lambda rho: jaxbc.wall_dissipation(0.5, 0.1, 0.3, rho_p=rho, alpha_max=0.65, e_w=0.9)
    )
    assert np.isnan(float(g(-1.0)))


def test_lower_level_exact_checks_its_domain_too():
    # before: phi_prime_exact(0.5, -1.0) returned -phi'(0.5, 1) silently
    with pytest.raises(ValueError, match=r"k must lie in \[0, inf\]; got -1.0"):
        jaxbc.exact.phi_prime_exact(0.5, -1.0)
    assert np.isnan(float(jax.jit(jaxbc.exact.phi_prime_exact)(0.5, -1.0)))
    # integers are promoted: phi'(0, 2) = 2 atan(2)/(7 pi) (docs/model.md)
    assert float(jaxbc.exact.phi_prime_exact(0, 2)) == pytest.approx(2 * np.arctan(2) / (7 * np.pi))
