"""Block-banded linear algebra against dense references (``jnp.linalg.solve``, dense matrices).

Random well-conditioned block-tridiagonal bordered systems, several block sizes and border
widths; the coloured-JVP assembly of a banded linear map against the dense matrix it applies;
the hand-written transposed substitution against the dense ``J^T`` (also under ``vmap`` and as
the transpose JAX uses in reverse mode), and derivatives in the matrix against the closed form.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbc._src.solvers import banded


def random_system(rng, m, k, q):
    """Blocks of a block diagonally dominant bordered matrix and its dense form."""
    lower = rng.standard_normal((m, k, k))
    upper = rng.standard_normal((m, k, k))
    diag = rng.standard_normal((m, k, k)) + 4.0 * k * np.eye(k)
    lower[0] = 0.0
    upper[-1] = 0.0
    b = rng.standard_normal((m, k, q))
    c = rng.standard_normal((m, k, q))
    d = rng.standard_normal((q, q))
    n = m * k
    dense = np.zeros((n + q, n + q))
    for i in range(m):
        dense[i * k : (i + 1) * k, i * k : (i + 1) * k] = diag[i]
        if i > 0:
            dense[i * k : (i + 1) * k, (i - 1) * k : i * k] = lower[i]
        if i < m - 1:
            dense[i * k : (i + 1) * k, (i + 1) * k : (i + 2) * k] = upper[i]
    dense[:n, n:] = b.reshape(n, q)
    dense[n:, :n] = c.reshape(n, q).T
    dense[n:, n:] = d
    matrix = banded.BlockTridiagonal(*(jnp.asarray(a) for a in (lower, diag, upper)))
    system = banded.Bordered(matrix, jnp.asarray(b), jnp.asarray(c), jnp.asarray(d))
    return system, dense


@pytest.mark.parametrize("m, k, q", [(1, 3, 1), (7, 6, 1), (9, 2, 3), (16, 5, 2)])
def test_bordered_solve_matches_dense(m, k, q):
    rng = np.random.default_rng(100 * m + 10 * k + q)
    system, dense = random_system(rng, m, k, q)
    assert np.linalg.cond(dense) < 1e4  # well conditioned: the comparison is meaningful
    r = rng.standard_normal((m, k))
    s = rng.standard_normal(q)
    x, p = jax.jit(banded.bordered_solve)(system, jnp.asarray(r), jnp.asarray(s))
    ref = jnp.linalg.solve(jnp.asarray(dense), jnp.concatenate([r.ravel(), s]))
    np.testing.assert_allclose(np.concatenate([np.ravel(x), p]), ref, rtol=0, atol=1e-12)
    # the shape of r is kept (node-major vectors of any shape)
    x2, _ = banded.bordered_solve(system, jnp.asarray(r.reshape(-1)), jnp.asarray(s))
    assert x2.shape == (m * k,)
    np.testing.assert_allclose(x2, np.ravel(x), rtol=0, atol=1e-14)


def test_block_tridiagonal_several_right_hand_sides():
    rng = np.random.default_rng(1)
    m, k, p = 8, 4, 3
    system, dense = random_system(rng, m, k, 1)
    a = dense[: m * k, : m * k]
    rhs = rng.standard_normal((m, k, p))
    x = banded.block_tridiagonal_solve(system.matrix, jnp.asarray(rhs))
    ref = np.linalg.solve(a, rhs.reshape(m * k, p))
    np.testing.assert_allclose(np.asarray(x).reshape(m * k, p), ref, rtol=0, atol=1e-12)


def test_bordered_solve_is_linear_and_transposable():
    # custom_root transposes the tangent solve for reverse mode: the VJP must be A^-T
    rng = np.random.default_rng(2)
    m, k, q = 6, 3, 1
    system, dense = random_system(rng, m, k, q)
    factors = banded.bordered_factor(system)
    r0, s0 = jnp.zeros((m, k)), jnp.zeros(q)
    transpose = jax.linear_transpose(lambda r, s: banded.bordered_substitute(factors, r, s), r0, s0)
    gx = rng.standard_normal((m, k))
    gp = rng.standard_normal(q)
    tr, ts = transpose((jnp.asarray(gx), jnp.asarray(gp)))
    ref = np.linalg.solve(dense.T, np.concatenate([gx.ravel(), gp]))
    np.testing.assert_allclose(np.concatenate([np.ravel(tr), ts]), ref, rtol=0, atol=1e-12)


def random_banded_map(rng, rows, nvar, bandwidth, q):
    """Dense matrix of a bordered map whose node equations see nodes within ``bandwidth``."""
    n = rows * nvar
    node = np.repeat(np.arange(rows), nvar)
    mask = np.abs(node[:, None] - node[None, :]) <= bandwidth
    dense = np.zeros((n + q, n + q))
    dense[:n, :n] = rng.standard_normal((n, n)) * mask
    dense[:n, n:] = rng.standard_normal((n, q))
    dense[n:, :] = rng.standard_normal((q, n + q))
    return dense


def blocks_to_dense(system):
    """Dense form of a :class:`banded.Bordered` (test-side, from its fields)."""
    a = system.matrix
    m, k, _ = a.diag.shape
    q = system.d.shape[0]
    n = m * k
    out = np.zeros((n + q, n + q))
    for i in range(m):
        out[i * k : (i + 1) * k, i * k : (i + 1) * k] = a.diag[i]
        if i > 0:
            out[i * k : (i + 1) * k, (i - 1) * k : i * k] = a.lower[i]
        if i < m - 1:
            out[i * k : (i + 1) * k, (i + 1) * k : (i + 2) * k] = a.upper[i]
    assert not np.any(np.asarray(a.lower[0])) and not np.any(np.asarray(a.upper[-1]))
    out[:n, n:] = np.asarray(system.b).reshape(n, q)
    out[n:, :n] = np.asarray(system.c).reshape(n, q).T
    out[n:, n:] = system.d
    return out


@pytest.mark.parametrize("rows, nvar, bandwidth, q", [(10, 3, 2, 1), (9, 2, 1, 2), (12, 1, 3, 1)])
def test_coloured_assembly_recovers_the_matrix(rows, nvar, bandwidth, q):
    rng = np.random.default_rng(rows + nvar + bandwidth)
    dense = jnp.asarray(random_banded_map(rng, rows, nvar, bandwidth, q))
    n = rows * nvar

    def lin(dx, dp):
        out = dense @ jnp.concatenate([dx.ravel(), dp])
        return out[:n].reshape(rows, nvar), out[n:]

    system = banded.assemble_bordered(lin, (rows, nvar), q, bandwidth, jnp.float64)
    np.testing.assert_allclose(blocks_to_dense(system), dense, rtol=0, atol=1e-14)
    plain = banded.assemble_block_tridiagonal(
        lambda dx: lin(dx, jnp.zeros(q))[0], (rows, nvar), bandwidth, jnp.float64
    )
    leaves = zip(
        jax.tree_util.tree_leaves(plain), jax.tree_util.tree_leaves(system.matrix), strict=True
    )
    for got, ref in leaves:
        np.testing.assert_array_equal(got, ref)


def test_shift_diagonal():
    rng = np.random.default_rng(3)
    system, dense = random_system(rng, 4, 3, 1)
    shift = rng.random((4, 3))
    shifted = banded.shift_diagonal(system.matrix, jnp.asarray(shift))
    out = blocks_to_dense(banded.Bordered(shifted, system.b, system.c, system.d))
    np.testing.assert_allclose(out, dense - np.diag(np.concatenate([shift.ravel(), [0.0]])))


def test_layout_errors():
    lin = lambda dx: dx
    with pytest.raises(ValueError, match="multiple of max"):
        banded.assemble_block_tridiagonal(lin, (7, 2), 2, jnp.float64)
    with pytest.raises(ValueError, match="bandwidth must be >= 0"):
        banded.assemble_block_tridiagonal(lin, (8, 2), -1, jnp.float64)
    with pytest.raises(ValueError, match="n_border must be >= 1"):
        banded.assemble_bordered(lambda dx, dp: (dx, dp), (8, 2), 0, 2, jnp.float64)


def _transposed_scans(jaxpr) -> int:
    """Scans at the top level of a jaxpr (not inside a `custom_linear_solve`)."""
    return sum(eqn.primitive.name == "scan" for eqn in jaxpr.eqns)


@pytest.mark.parametrize("m, k, q", [(1, 3, 1), (7, 6, 1), (9, 2, 3)])
def test_transposed_substitution_matches_the_dense_transpose(m, k, q):
    # J^T y = c with the factors of J: a transposed sweep and the transposed Schur border
    rng = np.random.default_rng(7 * m + k + q)
    system, dense = random_system(rng, m, k, q)
    factors = banded.bordered_factor(system)
    r, s = rng.standard_normal((m, k)), rng.standard_normal(q)
    x, p = jax.jit(banded.bordered_substitute_transpose)(factors, jnp.asarray(r), jnp.asarray(s))
    ref = np.linalg.solve(dense.T, np.concatenate([r.ravel(), s]))
    np.testing.assert_allclose(np.concatenate([np.ravel(x), p]), ref, rtol=0, atol=1e-12)
    # the banded part alone, one and several right-hand sides
    a = dense[: m * k, : m * k]
    for rhs in (rng.standard_normal((m, k)), rng.standard_normal((m, k, 3))):
        y = banded.block_tridiagonal_substitute_transpose(factors.factors, jnp.asarray(rhs))
        ref = np.linalg.solve(a.T, rhs.reshape(m * k, -1))
        np.testing.assert_allclose(np.asarray(y).reshape(m * k, -1), ref, rtol=0, atol=1e-12)


def test_reverse_mode_uses_the_explicit_transpose():
    # the transpose of the substitution is the hand-written sweep (inside one
    # custom_linear_solve), not JAX's transpose of the substitution scans; it and its own
    # transpose agree with the dense J^-T and J^-1
    rng = np.random.default_rng(4)
    m, k, q = 8, 4, 2
    system, dense = random_system(rng, m, k, q)
    factors = banded.bordered_factor(system)
    zeros = jnp.zeros((m, k)), jnp.zeros(q)
    sub = lambda r, s: banded.bordered_substitute(factors, r, s)  # noqa: E731
    transpose = jax.linear_transpose(sub, *zeros)
    jaxpr = jax.make_jaxpr(transpose)(zeros).jaxpr
    assert _transposed_scans(jaxpr) == 0
    assert [e.primitive.name for e in jaxpr.eqns].count("custom_linear_solve") == 1
    gx, gp = rng.standard_normal((m, k)), rng.standard_normal(q)
    tr, ts = transpose((jnp.asarray(gx), jnp.asarray(gp)))
    ref = np.linalg.solve(dense.T, np.concatenate([gx.ravel(), gp]))
    np.testing.assert_allclose(np.concatenate([np.ravel(tr), ts]), ref, rtol=0, atol=1e-12)
    back = jax.linear_transpose(transpose, zeros)
    ((bx, bp),) = back((jnp.asarray(gx), jnp.asarray(gp)))
    ref = np.linalg.solve(dense, np.concatenate([gx.ravel(), gp]))
    np.testing.assert_allclose(np.concatenate([np.ravel(bx), bp]), ref, rtol=0, atol=1e-12)


def test_substitutions_under_vmap():
    rng = np.random.default_rng(5)
    m, k, q, batch = 5, 3, 2, 4
    system, dense = random_system(rng, m, k, q)
    factors = banded.bordered_factor(system)
    r, s = rng.standard_normal((batch, m, k)), rng.standard_normal((batch, q))
    for fun, mat in ((banded.bordered_substitute, dense),
                     (banded.bordered_substitute_transpose, dense.T)):  # fmt: skip
        x, p = jax.vmap(fun, in_axes=(None, 0, 0))(factors, jnp.asarray(r), jnp.asarray(s))
        ref = np.linalg.solve(mat, np.concatenate([r.reshape(batch, -1), s], axis=1).T).T
        np.testing.assert_allclose(np.concatenate([np.asarray(x).reshape(batch, -1), p], 1),
                                   ref, rtol=0, atol=1e-12)  # fmt: skip
    # and a transpose under vmap: the cotangent of a batch of solves
    vjp = jax.vmap(lambda g: jax.vjp(lambda b: banded.bordered_substitute(
        factors, b[: m * k].reshape(m, k), b[m * k :]), jnp.zeros(m * k + q))[1](
        (g[: m * k].reshape(m, k), g[m * k :]))[0])  # fmt: skip
    g = rng.standard_normal((batch, m * k + q))
    np.testing.assert_allclose(vjp(jnp.asarray(g)), np.linalg.solve(dense.T, g.T).T,
                               rtol=0, atol=1e-12)  # fmt: skip


def test_derivatives_with_respect_to_the_matrix():
    # d(M^-1 b) = -M^-1 dM M^-1 b, forward and reverse (through the factors: the map M is
    # rebuilt from them), against the dense closed form
    rng = np.random.default_rng(6)
    m, k, q = 6, 3, 2
    system, dense = random_system(rng, m, k, q)
    dsystem, ddense = random_system(np.random.default_rng(60), m, k, q)
    ddense = ddense - 4.0 * k * np.eye(m * k + q) * (np.arange(m * k + q) < m * k)
    dsystem = shifted_blocks(dsystem, -4.0 * k)
    r, s = rng.standard_normal((m, k)), rng.standard_normal(q)
    b = np.concatenate([r.ravel(), s])

    def solve(t):
        sys_t = jax.tree_util.tree_map(lambda a, da: a + t * da, system, dsystem)
        x, p = banded.bordered_solve(sys_t, jnp.asarray(r), jnp.asarray(s))
        return jnp.concatenate([x.ravel(), p])

    x = np.linalg.solve(dense, b)
    ref = -np.linalg.solve(dense, ddense @ x)
    _, tangent = jax.jvp(solve, (0.0,), (1.0,))
    np.testing.assert_allclose(tangent, ref, rtol=0, atol=1e-11)
    g = rng.standard_normal(m * k + q)
    np.testing.assert_allclose(jax.grad(lambda t: solve(t) @ g)(0.0), ref @ g, rtol=1e-11)


def shifted_blocks(system, shift):
    """`system` with `shift` added to the diagonal of every diagonal block."""
    a = system.matrix
    eye = np.eye(a.diag.shape[-1])
    return banded.Bordered(banded.BlockTridiagonal(a.lower, a.diag + shift * eye, a.upper),
                           system.b, system.c, system.d)  # fmt: skip


def test_factor_with_block_diagonal_coupling_matches_dense():
    # neighbour blocks that couple node to node only (a grid line against its neighbours)
    rng = np.random.default_rng(7)
    m, nodes, c, q = 6, 5, 3, 2
    k = nodes * c
    system, _ = random_system(rng, m, k, q)
    keep = np.kron(np.eye(nodes), np.ones((c, c)))
    a = system.matrix
    matrix = banded.BlockTridiagonal(a.lower * keep, a.diag, a.upper * keep)
    system = banded.Bordered(matrix, system.b, system.c, system.d)
    dense = blocks_to_dense(system)
    r, s = rng.standard_normal((m, k)), rng.standard_normal(q)
    factors = jax.jit(lambda sy: banded.bordered_factor(sy, coupling=c))(system)
    x, p = banded.bordered_substitute(factors, jnp.asarray(r), jnp.asarray(s))
    ref = np.linalg.solve(dense, np.concatenate([r.ravel(), s]))
    np.testing.assert_allclose(np.concatenate([np.ravel(x), p]), ref, rtol=0, atol=1e-12)
