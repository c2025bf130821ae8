"""Batched solves: an array on any field of a scene's inputs is a batch of solves, one program.

References independent of the batching: the closed form of the docs' heat scene (mpmath, see
tests/test_driver.py) for every member, and for Couette each member's own energy balance
(the wall work equals the bulk and wall dissipation) and the member solved alone.
"""

import re
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbc import couette
from jaxbc._src.solvers import driver
from tests.test_driver import U_INF, U_MEAN, _closed_form

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.search(
    r"## Adding a scene\n.*?```python\n(.*?)```", (ROOT / "docs" / "solvers.md").read_text(), re.S
).group(1)


@pytest.fixture(scope="module")
def scene():
    ns: dict = {}
    exec(compile(BLOCK, "docs/solvers.md", "exec"), ns)  # noqa: S102
    return ns


def test_a_batched_field_solves_every_member(scene):
    solve, wall = scene["solve_heating"], scene["RobinWall"]
    hs = np.array([0.5, 2.0, 10.0])
    sol = solve(wall(jnp.asarray(hs), U_INF), U_MEAN, n_cells=32)
    assert sol.source.shape == (3,) and sol.u.shape == (3, 32) and sol.x.shape == (3, 32)
    assert np.all(np.asarray(sol.converged))
    for h, lam in zip(hs, np.asarray(sol.source), strict=True):
        assert lam == pytest.approx(float(_closed_form(h)[1]), rel=1e-3)  # 32 cells
        alone = solve(wall(float(h), U_INF), U_MEAN, n_cells=32).source
        assert lam == pytest.approx(float(alone), rel=1e-13)


def test_batched_fields_broadcast_and_differentiate(scene):
    solve, wall = scene["solve_heating"], scene["RobinWall"]
    hs, ts = jnp.array([[1.0], [4.0]]), jnp.array([0.0, 0.2, -0.1])
    sol = solve(wall(hs, ts), U_MEAN, n_cells=16)
    assert sol.source.shape == (2, 3)
    ref = _closed_form(4.0, u_inf=-0.1)[1]
    assert float(sol.source[1, 2]) == pytest.approx(float(ref), rel=1e-2)  # 16 cells

    # the gradient of a batch is each member's, against central differences
    def total(h):
        return jnp.sum(solve(wall(h, U_INF), U_MEAN, n_cells=16).source)

    h0 = jnp.array([1.0, 3.0])
    g = np.asarray(jax.grad(total)(h0))
    d = 1e-5
    for i in range(2):
        e = np.eye(2)[i] * d
        fd = (float(total(h0 + e)) - float(total(h0 - e))) / (2 * d)
        assert g[i] == pytest.approx(fd, rel=1e-6)
    with pytest.raises(ValueError, match="do not broadcast"):
        solve(wall(jnp.ones(2), jnp.zeros(3)), U_MEAN, n_cells=16)
    with pytest.raises(ValueError, match="h must lie in"):  # every entry checked
        solve(wall(jnp.array([1.0, -1.0]), U_INF), U_MEAN, n_cells=16)


def test_a_failed_member_is_flagged_and_the_others_unaffected(scene):
    solve, wall = scene["solve_heating"], scene["RobinWall"]
    hs = jnp.array([2.0, jnp.nan, 0.5, 2.0])
    f = jax.jit(jax.vmap(lambda h: solve(wall(h, U_INF), U_MEAN, n_cells=16, throw=False)))
    sol = f(hs)
    ok = np.asarray(sol.converged)
    assert ok.tolist() == [True, False, True, True]
    assert int(sol.result[1]) == int(driver.RESULTS.nonfinite)
    assert np.isnan(float(sol.source[1])) and np.all(np.isfinite(np.asarray(sol.source)[ok]))
    alone = float(solve(wall(0.5, U_INF), U_MEAN, n_cells=16).source)
    assert float(sol.source[2]) == pytest.approx(alone, rel=1e-13)
    assert float(sol.source[0]) == float(sol.source[3])


def test_couette_walls_batched():
    flow, mat = couette.CouetteFlow(), couette.Material()
    mus = jnp.array([0.2, 0.4])
    walls = couette.Wall(mu=mus, e_w=0.9, method="exact")
    sol = couette.solve_couette(flow, mat, walls, n_cells=16)
    assert sol.slip.shape == (2, 2) and np.all(np.asarray(sol.converged))
    for i, mu in enumerate(np.asarray(mus)):
        w = couette.Wall(mu=float(mu), e_w=0.9, method="exact")
        member = jax.tree_util.tree_map(lambda a, i=i: a[i], sol)
        budget = couette.energy_budget(member, flow, mat, w)
        assert abs(float(budget["imbalance"])) <= 1e-8 * abs(float(budget["wall_work"]))
        alone = couette.solve_couette(flow, mat, w, n_cells=16)
        np.testing.assert_allclose(member.slip, alone.slip, rtol=1e-12)
