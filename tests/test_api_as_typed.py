"""The API as a user types it (issue 24): wall models called as the README says, one positional
order for every wall term, a clean namespace, and range messages that state what is accepted."""

from __future__ import annotations

import inspect
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxbc
from jaxbc import boundary


@pytest.fixture(scope="module")
def wu_model():
    return jaxbc.wall_model(jaxbc.WuEtAl(0.3, 0.9), rtol=1e-10)


def test_wall_model_law_is_the_default_law(wu_model):
    # README: "a wall model's default law is its own"; the reference is the accurate method
    # (quadrature) for the same wall, which the model is certified against
    m = wu_model
    u, th = np.array([0.0, 0.5, -2.0, 40.0]), 0.01
    ref = jaxbc.specularity(u, th, law=m.law, method="quadrature")
    tol = float(m.max_rel_error)
    for got in (
        jaxbc.specularity(u, th, method=m),
        jaxbc.specularity(u, th, mu=0.3, method=m),  # its own mu: agrees
        jaxbc.specularity(u, th, mu=0.3, e_w=0.9, law="wu", method=m),  # by name, as before
    ):
        np.testing.assert_allclose(np.asarray(got), np.asarray(ref), rtol=tol, atol=0)
    r = jnp.asarray([0.0, 1.5, 30.0])
    k = 3.5 * 0.3 * 1.9  # 1.9949999999999999: the law's k to rounding
    for got in (
        m(r, k),
        m(r, law=m.law),
        m(r, 1.995, law=m.law),
        jaxbc.effective_specularity(r, method=m),
    ):
        np.testing.assert_array_equal(np.asarray(got), np.asarray(m(r)))
    s = jaxbc.collisional_wall_stress(0.5, 0.01, 0.3, rho_p=2500.0, alpha_max=0.65, method=m)
    s_ref = jaxbc.collisional_wall_stress(
        0.5, 0.01, 0.3, rho_p=2500.0, alpha_max=0.65, law=m.law, method="quadrature"
    )
    assert float(s) == pytest.approx(float(s_ref), rel=tol)
    q = jaxbc.granular_energy_flux(0.5, 0.01, 0.3, rho_p=2500.0, alpha_max=0.65, method=m)
    assert np.isfinite(float(q))


def test_wall_model_given_values_must_be_its_own(wu_model):
    m = wu_model
    with pytest.raises(ValueError, match=r"mu conflicts with law=WuEtAl.*mu = 0\.3"):
        jaxbc.specularity(0.5, 0.01, mu=0.4, method=m)
    with pytest.raises(
        ValueError, match=r"k conflicts with law=WuEtAl.*k = 2 given, the law's own .* is 1\.995"
    ):
        m(0.5, 2.0)
    with pytest.raises(ValueError, match=r"e_w conflicts with law=WuEtAl"):
        jaxbc.granular_energy_flux(0.5, 0.01, 0.3, rho_p=2500.0, alpha_max=0.65, e_w=0.8, method=m)
    # traced: NaN where the given value differs, the model's value where it agrees
    f = jax.jit(lambda mu: jaxbc.specularity(0.5, 0.01, mu=mu, method=m))
    got = np.asarray(f(jnp.asarray([0.3, 0.4])))
    want = float(jaxbc.specularity(0.5, 0.01, method=m))  # eager: another fusion, an ulp apart
    assert got[0] == pytest.approx(want, rel=4 * np.finfo(np.float64).eps) and np.isnan(got[1])


def test_wall_model_pieces_and_short_repr(wu_model):
    m = wu_model
    # `pieces` is the pieces of [0, R_T]; the tail is one more series (the rows of coef)
    assert m.coef.shape == (m.pieces + 1, m.terms) == (21, 12)
    text = repr(m)
    assert len(text) < 300, len(text)
    for part in ("WuEtAl(mu=0.3, e_w=0.9, nu=0.3)", "pieces=20 (+ tail)", "terms=12", "rtol=1e-10"):
        assert part in text, text
    assert f"max_rel_error={float(m.max_rel_error):.2g}" in text


WALL_TERMS = (
    boundary.collisional_wall_stress,
    boundary.slip_residual,
    boundary.wall_dissipation,
    boundary.granular_energy_flux,
    boundary.energy_flux_residual,
)


@pytest.mark.parametrize("fn", WALL_TERMS, ids=lambda f: f.__name__)
def test_wall_terms_take_one_positional_order(fn):
    params = list(inspect.signature(fn).parameters.values())
    positional = [p.name for p in params if p.kind is p.POSITIONAL_OR_KEYWORD]
    assert positional == ["u_slip", "theta", "alpha"], positional
    assert all(p.kind in (p.KEYWORD_ONLY, p.VAR_KEYWORD) for p in params[3:])


def test_wall_terms_one_state_one_balance():
    # Eq. 28 from the parts, all called with the same state: q_in - (u S - D)
    u, th, a = jnp.asarray([0.4, -1.2]), 0.02, 0.3
    kw = dict(rho_p=2500.0, alpha_max=0.65, mu=0.3, e_w=0.9)
    s = jaxbc.collisional_wall_stress(u, th, a, **kw)
    d = jaxbc.wall_dissipation(u, th, a, rho_p=2500.0, alpha_max=0.65, e_w=0.9)
    assert d.shape == u.shape
    # D (Eq. 29) does not depend on the slip: (pi sqrt3/4) rho_p (alpha g0/alpha_max)(1-e^2) T^1.5
    g0 = 1.0 / (1.0 - (a / 0.65) ** (1.0 / 3.0))
    d_ref = math.pi * math.sqrt(3) / 4 * 2500.0 * a * g0 / 0.65 * (1 - 0.81) * th**1.5
    np.testing.assert_allclose(np.asarray(d), d_ref, rtol=1e-13)
    d_of_u = lambda v: jaxbc.wall_dissipation(v, th, a, rho_p=2500.0, alpha_max=0.65, e_w=0.9)  # noqa: E731
    assert float(jax.grad(d_of_u)(0.4)) == 0.0
    res = jaxbc.energy_flux_residual(u, th, a, conductive_flux_into_flow=1.5, **kw)
    np.testing.assert_allclose(np.asarray(res), 1.5 - (np.asarray(u * s) - d_ref), rtol=1e-13)
    t = jaxbc.slip_residual(u, th, a, traction=-np.asarray(s), **kw)
    np.testing.assert_allclose(np.asarray(t), 0.0, atol=1e-12 * float(jnp.max(jnp.abs(s))))


def test_dir_jaxbc_is_its_public_names():
    public = {n for n in dir(jaxbc) if not n.startswith("_")}
    assert public == set(jaxbc.__all__), public ^ set(jaxbc.__all__)


def test_mu_inf_is_in_the_domain_and_the_message_says_so():
    # MODEL.md: phi'(0, k) -> 1/7 as k -> inf (no sliding); at k = inf every finite r gives
    # g'(0) = 1/7 for the rigid body
    got = jaxbc.specularity(np.array([0.0, 0.5, 30.0]), 0.01, mu=np.inf, e_w=0.9)
    np.testing.assert_array_equal(np.asarray(got), 1.0 / 7.0)
    for mu in (0.3, 1e3, 1e8):  # approached from finite mu
        assert float(jaxbc.specularity(0.0, 0.01, mu=mu, e_w=0.9)) <= 1.0 / 7.0
    assert float(jaxbc.specularity(0.0, 0.01, mu=1e8, e_w=0.9)) == pytest.approx(1 / 7, rel=1e-8)
    with pytest.raises(ValueError, match=r"^mu must lie in \[0, inf\]; got -1"):
        jaxbc.specularity(0.5, 0.01, mu=-1.0, e_w=0.9)
    with pytest.raises(ValueError, match=r"^e_w must lie in \[0, 1\]"):
        jaxbc.specularity(0.5, 0.01, mu=0.3, e_w=1.5)


def test_wall_models_page_snippet_runs():
    # docs/wall_models.md's first example, as a user pastes it (it used an undefined `r`)
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "wall_models.md").read_text()
    code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    ns: dict = {}
    exec(compile(code, "docs/wall_models.md", "exec"), ns)  # noqa: S102
    model = ns["model"]
    np.testing.assert_array_equal(np.asarray(ns["phi_p"]), np.asarray(model.phi(ns["r"])))
    assert float(ns["phi"]) == float(jaxbc.specularity(0.5, 0.01, law=model.law, method=model))
