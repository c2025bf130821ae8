r"""Block-banded linear algebra: block-tridiagonal LU, bordered Schur solves, coloured assembly.

Nothing here knows about a flow. The unknowns of a one-dimensional discretisation are `rows`
nodes of `nvar` components each; an equation at node `i` involves nodes `j` with
`|i - j| <= bandwidth`. Grouping `g = max(bandwidth, 1)` consecutive nodes into one block of
size `k = g nvar` makes the Jacobian block tridiagonal (`M = rows / g` blocks). A few
global unknowns `p` (`q` of them: a pressure level, an eigenvalue, a flow rate) with as
many global equations border it::

    [ A    B ] [x]   [r]        A: block tridiagonal (M blocks of k x k)
    [ C^T  D ] [p] = [s]        B, C: (M, k, q);  D: (q, q)

:func:`bordered_solve` eliminates `x` by the Schur complement `S = D - C^T A^{-1} B` in
`O(M k^3 + M k^2 q)`. The factorisation depends only on the matrix and the substitution is
linear in the right-hand side, so a solve is transposable in `(r, s)`: what an implicit
tangent solve needs for reverse-mode derivatives. The transpose is written out, not left to
JAX's transpose of the substitution scans: solving `J^T y = c` with the factors of `J` is a
transposed block-tridiagonal sweep (`A^T = U^T L^T`) and the transposed Schur border
(:func:`bordered_substitute_transpose`), and :func:`bordered_substitute` is a
:func:`jax.lax.custom_linear_solve` whose transpose is that sweep (its matrix-vector
product, rebuilt from the factors, gives the derivatives in the matrix).
:class:`BorderedNewtonSolver` packages the assembly, a pseudo-time shift and the solve as
the linear solver of a Newton step.

:func:`assemble_bordered` materialises such a matrix from a linear map (a `jax.linearize`
result: the residual is not evaluated again) with `(2 bandwidth + 1) nvar + q` JVPs
(columns `j` and `j + 2 bandwidth + 1` never meet in one equation, so they share a seed)
and `q` transposes of the border rows for the dense rows `C^T`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxbc._src.pytree import pytree

__all__ = [
    "BorderedNewtonSolver",
    "BlockTridiagonal",
    "BlockTridiagonalLU",
    "Bordered",
    "BorderedLU",
    "assemble_block_tridiagonal",
    "assemble_bordered",
    "block_tridiagonal_factor",
    "block_tridiagonal_solve",
    "block_tridiagonal_substitute",
    "block_tridiagonal_substitute_transpose",
    "coloured_jvps",
    "bordered_factor",
    "bordered_solve",
    "bordered_substitute",
    "bordered_substitute_transpose",
    "shift_diagonal",
]


@pytree
class BlockTridiagonal:
    """Block-tridiagonal matrix: block row `K` is `lower[K], diag[K], upper[K]`.

    Each field has shape `(M, k, k)`; `lower[0]` and `upper[M - 1]` lie outside the
    matrix and must be zero.
    """

    lower: jax.Array
    diag: jax.Array
    upper: jax.Array


@pytree
class BlockTridiagonalLU:
    """Block-Thomas factors `A = L U`: `lower` blocks `L_K`, the eliminated diagonal blocks
    `S_K = D_K - L_K U'_{K-1}` (`eliminated`), their `inverse` and the reduced upper blocks
    `U'_K = S_K^{-1} U_K` (`upper`). `L` is block lower bidiagonal (`S_K` on the diagonal,
    `L_K` below), `U` unit block upper bidiagonal (`U'_K` above)."""

    lower: jax.Array
    inverse: jax.Array
    upper: jax.Array
    eliminated: jax.Array


@pytree
class Bordered:
    """Bordered matrix `[A B; C^T D]`: `A` a :class:`BlockTridiagonal`, `B, C` of shape
    `(M, k, q)`, `D` of shape `(q, q)`."""

    matrix: BlockTridiagonal
    b: jax.Array
    c: jax.Array
    d: jax.Array


@pytree
class BorderedLU:
    """Factors of a :class:`Bordered` matrix: `A`'s, `Z = A^{-1} B`, `C` and the Schur
    complement `D - C^T Z`."""

    factors: BlockTridiagonalLU
    z: jax.Array
    c: jax.Array
    schur: jax.Array


def block_tridiagonal_factor(
    matrix: BlockTridiagonal, *, coupling: int | None = None
) -> BlockTridiagonalLU:
    """Block-Thomas factorisation (a pivoted LU of each eliminated diagonal block).

    The eliminated blocks are inverted once here (from their pivoted LU), so that each
    substitution is matrix products only: small scan bodies compile fast, and one
    factorisation serves several right-hand sides.

    Parameters
    ----------
    matrix : BlockTridiagonal
        Blocks of shape `(M, k, k)`.
    coupling : int, optional
        The `lower` and `upper` blocks are block diagonal, of `k / coupling` blocks of
        `coupling x coupling` (a grid line against its neighbours, one node each): their
        products then cost `O(k^2 coupling)`, not `O(k^3)` (static). Entries outside those
        diagonal blocks are ignored.

    Returns
    -------
    BlockTridiagonalLU
        Factors for :func:`block_tridiagonal_substitute`. No pivoting across blocks: the
        eliminated diagonal blocks must be non-singular (true for block diagonally dominant
        matrices and for the Jacobians of well-posed discretisations).
    """
    lower, diag, upper = matrix.lower, matrix.diag, matrix.upper
    k = diag.shape[-1]
    eye = jnp.eye(k, dtype=diag.dtype)
    c = coupling

    def diagonal_blocks(a):  # (k, k) -> (k / c, c, c)
        a = a.reshape(k // c, c, k // c, c)
        return jnp.einsum("iaib->iab", a)

    def forward(c_prev, blocks):
        lo, di, up = blocks
        if c is None:
            s = di - lo @ c_prev
        else:
            prod = jnp.einsum("iab,ibk->iak", diagonal_blocks(lo), c_prev.reshape(k // c, c, k))
            s = di - prod.reshape(k, k)
        # lu_factor/lu_solve: the same LAPACK factorisation; lax.linalg.lu's permutation
        # and triangular solves on the identity cost 15x more at k = 144 (a duct's two grid
        # lines), the same at k <= 8
        inv = jax.scipy.linalg.lu_solve(jax.scipy.linalg.lu_factor(s), eye)
        if c is None:
            c_new = inv @ up
        else:
            prod = jnp.einsum("kia,iab->kib", inv.reshape(k, k // c, c), diagonal_blocks(up))
            c_new = prod.reshape(k, k)
        return c_new, (inv, c_new, s)

    zero = jnp.zeros((k, k), diag.dtype)
    _, (invs, cs, ss) = jax.lax.scan(forward, zero, (lower, diag, upper))
    return BlockTridiagonalLU(lower=lower, inverse=invs, upper=cs, eliminated=ss)


def _mul(a: jax.Array, v: jax.Array) -> jax.Array:
    """Blocks `(M, k, k)` times block vectors `(M, k)` or `(M, k, p)`."""
    return jnp.einsum("mij,mj...->mi...", a, v)


def _tmul(a: jax.Array, v: jax.Array) -> jax.Array:
    """Transposed blocks `(M, k, k)` times block vectors `(M, k)` or `(M, k, p)`."""
    return jnp.einsum("mji,mj...->mi...", a, v)


def _bt_apply(factors: BlockTridiagonalLU, x: jax.Array) -> jax.Array:
    """`A x = L (U x)` from the factors (no scan: two block products)."""
    zero = jnp.zeros_like(x[:1])
    y = x + _mul(factors.upper, jnp.concatenate([x[1:], zero]))
    return _mul(factors.eliminated, y) + _mul(factors.lower, jnp.concatenate([zero, y[:-1]]))


def _bt_solve(factors: BlockTridiagonalLU, rhs: jax.Array) -> jax.Array:
    """`A^{-1} rhs`: `L r' = rhs` forward, `U x = r'` backward."""
    carry0 = jnp.zeros(rhs.shape[1:], rhs.dtype)

    def forward(r_prev, blocks):
        lo, inv, r = blocks
        r_new = inv @ (r - lo @ r_prev)
        return r_new, r_new

    _, rs = jax.lax.scan(forward, carry0, (factors.lower, factors.inverse, rhs))

    def backward(x_next, blocks):
        c, r = blocks
        x = r - c @ x_next
        return x, x

    _, xs = jax.lax.scan(backward, carry0, (factors.upper, rs), reverse=True)
    return xs


def _bt_solve_transpose(factors: BlockTridiagonalLU, rhs: jax.Array) -> jax.Array:
    """`A^{-T} rhs = L^{-T} U^{-T} rhs`: `U^T z = rhs` forward (`z_K = rhs_K - U'_{K-1}^T
    z_{K-1}`), `L^T y = z` backward (`y_K = S_K^{-T} (z_K - L_{K+1}^T y_{K+1})`)."""
    carry0 = jnp.zeros(rhs.shape[1:], rhs.dtype)
    tr = lambda a: jnp.swapaxes(a, -1, -2)  # noqa: E731

    def forward(carry, blocks):  # carry: U'_{K-1}^T z_{K-1}
        up, c = blocks
        z = c - carry
        return tr(up) @ z, z

    _, zs = jax.lax.scan(forward, carry0, (factors.upper, rhs))

    def backward(carry, blocks):  # carry: L_{K+1}^T y_{K+1}
        lo, inv, z = blocks
        y = tr(inv) @ (z - carry)
        return tr(lo) @ y, y

    _, ys = jax.lax.scan(backward, carry0, (factors.lower, factors.inverse, zs), reverse=True)
    return ys


def block_tridiagonal_substitute(factors: BlockTridiagonalLU, rhs: jax.Array) -> jax.Array:
    """Solve with :func:`block_tridiagonal_factor`'s output; linear in `rhs`, with an
    explicit transpose.

    A :func:`jax.lax.custom_linear_solve`: its transpose (reverse-mode derivatives) is
    :func:`block_tridiagonal_substitute_transpose` with the same factors, not JAX's
    transpose of the substitution scans; derivatives with respect to the factors come
    from `A` rebuilt from them (`L U`).

    Parameters
    ----------
    factors : BlockTridiagonalLU
        Factors of `A`.
    rhs : jax.Array
        Right-hand side(s), shape `(M, k)` or `(M, k, p)` for `p` of them at once.

    Returns
    -------
    jax.Array
        `A^{-1} rhs`, the shape of `rhs`.
    """
    return jax.lax.custom_linear_solve(
        lambda x: _bt_apply(factors, x),
        rhs,
        lambda _, b: _bt_solve(factors, b),
        lambda _, b: _bt_solve_transpose(factors, b),
    )


def block_tridiagonal_substitute_transpose(
    factors: BlockTridiagonalLU, rhs: jax.Array
) -> jax.Array:
    """`A^{-T} rhs` with the factors of `A` (a transposed block-tridiagonal sweep).

    Parameters
    ----------
    factors : BlockTridiagonalLU
        Factors of `A` (:func:`block_tridiagonal_factor`).
    rhs : jax.Array
        Right-hand side(s), shape `(M, k)` or `(M, k, p)`.

    Returns
    -------
    jax.Array
        `y` with `A^T y = rhs`, the shape of `rhs`.
    """
    return jax.lax.custom_linear_solve(
        lambda x: _bt_apply_transpose(factors, x),
        rhs,
        lambda _, b: _bt_solve_transpose(factors, b),
        lambda _, b: _bt_solve(factors, b),
    )


def _bt_apply_transpose(factors: BlockTridiagonalLU, y: jax.Array) -> jax.Array:
    """`A^T y = U^T (L^T y)` from the factors."""
    zero = jnp.zeros_like(y[:1])
    z = _tmul(factors.eliminated, y) + jnp.concatenate([_tmul(factors.lower[1:], y[1:]), zero])
    return z + jnp.concatenate([zero, _tmul(factors.upper[:-1], z[:-1])])


def block_tridiagonal_solve(matrix: BlockTridiagonal, rhs: jax.Array) -> jax.Array:
    """Solve `A x = rhs` for block-tridiagonal `A` (`rhs` `(M, k)` or `(M, k, p)`).

    Parameters
    ----------
    matrix : BlockTridiagonal
        `A`.
    rhs : jax.Array
        Right-hand side(s).

    Returns
    -------
    jax.Array
        `x`, the shape of `rhs`.
    """
    return block_tridiagonal_substitute(block_tridiagonal_factor(matrix), rhs)


def bordered_factor(system: Bordered, *, coupling: int | None = None) -> BorderedLU:
    """Factor `[A B; C^T D]`: `A` by blocks, then the `q x q` Schur complement.

    Parameters
    ----------
    system : Bordered
        The matrix.
    coupling : int, optional
        As for :func:`block_tridiagonal_factor`.

    Returns
    -------
    BorderedLU
        Factors for :func:`bordered_substitute`.
    """
    factors = block_tridiagonal_factor(system.matrix, coupling=coupling)
    z = _bt_solve(factors, system.b)
    schur = system.d - jnp.einsum("mkq,mkr->qr", system.c, z)
    return BorderedLU(factors=factors, z=z, c=system.c, schur=schur)


def _schur_solve(schur: jax.Array, rhs: jax.Array) -> jax.Array:
    if schur.shape == (1, 1):  # one border unknown (a pressure level): a division
        return rhs / schur[0]
    return jnp.linalg.solve(schur, rhs)


def _bordered_split(factors: BorderedLU, b: jax.Array):
    m, k, _ = factors.z.shape
    return b[: m * k].reshape(m, k), b[m * k :]


def _bordered_apply(factors: BorderedLU, b: jax.Array) -> jax.Array:
    """`[A B; C^T D] [x; p]` from the factors: `u = x + Z p`, `(A u, C^T u + S p)`."""
    x, p = _bordered_split(factors, b)
    u = x + factors.z @ p
    s = jnp.einsum("mkq,mk->q", factors.c, u) + factors.schur @ p
    return jnp.concatenate([_bt_apply(factors.factors, u).ravel(), s])


def _bordered_apply_transpose(factors: BorderedLU, b: jax.Array) -> jax.Array:
    """`[A B; C^T D]^T [y; t] = (v, Z^T v + S^T t)`, `v = A^T y + C t`, from the factors
    (`B = A Z`, `D = S + C^T Z`)."""
    y, t = _bordered_split(factors, b)
    v = _bt_apply_transpose(factors.factors, y) + factors.c @ t
    s = jnp.einsum("mkq,mk->q", factors.z, v) + factors.schur.T @ t
    return jnp.concatenate([v.ravel(), s])


def _bordered_solve(factors: BorderedLU, b: jax.Array) -> jax.Array:
    """The Schur solve: `y = A^{-1} r`, `p = S^{-1} (s - C^T y)`, `x = y - Z p`."""
    r, s = _bordered_split(factors, b)
    y = _bt_solve(factors.factors, r)
    p = _schur_solve(factors.schur, s - jnp.einsum("mkq,mk->q", factors.c, y))
    return jnp.concatenate([(y - factors.z @ p).ravel(), p])


def _bordered_solve_transpose(factors: BorderedLU, b: jax.Array) -> jax.Array:
    """The transposed Schur solve: `p = S^{-T} (s - Z^T r)`, `x = A^{-T} (r - C p)`
    (`[A^T C; B^T D^T]` has the Schur complement `S^T`, and `B^T A^{-T} = Z^T`)."""
    r, s = _bordered_split(factors, b)
    p = _schur_solve(factors.schur.T, s - jnp.einsum("mkq,mk->q", factors.z, r))
    x = _bt_solve_transpose(factors.factors, r - factors.c @ p)
    return jnp.concatenate([x.ravel(), p])


def _bordered_linear_solve(factors: BorderedLU, r, s, transpose: bool, transposable: bool):
    apply, solve = _bordered_apply, _bordered_solve
    apply_t, solve_t = _bordered_apply_transpose, _bordered_solve_transpose
    if transpose:
        apply, solve, apply_t, solve_t = apply_t, solve_t, apply, solve
    # one flat right-hand side: a transpose needs every part of it linear (a part that
    # is a constant zero in a tangent, e.g. a border row independent of a parameter, is
    # no longer a separate input)
    b = jnp.concatenate([r.ravel(), s])
    if transposable:
        out = jax.lax.custom_linear_solve(
            lambda v: apply(factors, v),
            b,
            lambda _, v: solve(factors, v),
            lambda _, v: solve_t(factors, v),
        )
    else:  # the sweeps alone: nothing else is traced
        out = solve(factors, b)
    n = r.size
    return out[:n].reshape(r.shape), out[n:]


def bordered_substitute(
    factors: BorderedLU, r: jax.Array, s: jax.Array, *, transposable: bool = True
):
    """Solve with :func:`bordered_factor`'s output; linear in `(r, s)`, with an explicit
    transpose.

    A :func:`jax.lax.custom_linear_solve`: its transpose (reverse-mode derivatives) is
    :func:`bordered_substitute_transpose` with the same factors (a transposed
    block-tridiagonal sweep and the transposed Schur border), not JAX's transpose of the
    substitution scans. With `transposable=False`, the sweeps alone (what a solve that is
    never transposed, a Newton step, needs: less to trace).

    Parameters
    ----------
    factors : BorderedLU
        Factors of the bordered matrix.
    r : jax.Array
        Banded part of the right-hand side, `M k` entries in any shape (node-major).
    s : jax.Array
        Border part, shape `(q,)`.
    transposable : bool
        Bind the explicit transpose (default); `False` for a solve never transposed.

    Returns
    -------
    tuple of jax.Array
        `(x, p)`: `x` the shape of `r`, `p` the shape of `s`.
    """
    return _bordered_linear_solve(factors, r, s, transpose=False, transposable=transposable)


def bordered_substitute_transpose(factors: BorderedLU, r: jax.Array, s: jax.Array):
    """Solve `[A B; C^T D]^T [x; p] = [r; s]` with the factors of `[A B; C^T D]`.

    `p = S^{-T} (s - Z^T r)`, then `x = A^{-T} (r - C p)`: one transposed block-tridiagonal
    sweep (:func:`block_tridiagonal_substitute_transpose`), `S = D - C^T Z` the Schur
    complement and `Z = A^{-1} B` as factored. The transpose of
    :func:`bordered_substitute` (and its own transpose is that).

    Parameters
    ----------
    factors : BorderedLU
        Factors of the bordered matrix (:func:`bordered_factor`).
    r : jax.Array
        Banded part, `M k` entries in any shape (node-major).
    s : jax.Array
        Border part, shape `(q,)`.

    Returns
    -------
    tuple of jax.Array
        `(x, p)`: `x` the shape of `r`, `p` the shape of `s`.
    """
    return _bordered_linear_solve(factors, r, s, transpose=True, transposable=True)


def bordered_solve(system: Bordered, r: jax.Array, s: jax.Array):
    """Solve `[A B; C^T D] [x; p] = [r; s]` by the Schur complement of `A`.

    Parameters
    ----------
    system : Bordered
        The matrix.
    r : jax.Array
        Banded part of the right-hand side, `M k` entries in any shape (node-major).
    s : jax.Array
        Border part, shape `(q,)`.

    Returns
    -------
    tuple of jax.Array
        `(x, p)`: `x` the shape of `r`, `p` the shape of `s`.
    """
    return bordered_substitute(bordered_factor(system), r, s)


def shift_diagonal(matrix: BlockTridiagonal, shift: jax.Array) -> BlockTridiagonal:
    """`A - diag(shift)`, `shift` of shape `(M, k)` (pseudo-time or Levenberg damping).

    Parameters
    ----------
    matrix : BlockTridiagonal
        `A`.
    shift : jax.Array
        Diagonal to subtract, one entry per unknown, shape `(M, k)`.

    Returns
    -------
    BlockTridiagonal
        The shifted matrix.
    """
    k = matrix.diag.shape[-1]
    eye = jnp.eye(k, dtype=matrix.diag.dtype)
    return BlockTridiagonal(
        lower=matrix.lower, diag=matrix.diag - eye * shift[:, None, :], upper=matrix.upper
    )


def _layout(shape: tuple[int, int], bandwidth: int) -> tuple[int, int, int, int]:
    """`(rows, nvar, g, colours)`: nodes per block and seed colours for `bandwidth`."""
    rows, nvar = shape
    if bandwidth < 0:
        raise ValueError(f"bandwidth must be >= 0; got {bandwidth!r}.")
    g = max(bandwidth, 1)
    if rows % g:
        raise ValueError(f"rows ({rows}) must be a multiple of max(bandwidth, 1) = {g}.")
    return rows, nvar, g, 2 * bandwidth + 1


def _seeds(shape: tuple[int, int], bandwidth: int, dtype) -> jax.Array:
    """Coloured seeds `(colours nvar, rows, nvar)`: component `j` of nodes of one colour."""
    rows, nvar, _, colours = _layout(shape, bandwidth)
    seeds = np.zeros((colours, nvar, rows, nvar))
    for colour in range(colours):
        for comp in range(nvar):
            seeds[colour, comp, np.arange(rows) % colours == colour, comp] = 1.0
    return jnp.asarray(seeds.reshape(colours * nvar, rows, nvar), dtype)


def _band_blocks(jv: jax.Array, shape: tuple[int, int], bandwidth: int) -> BlockTridiagonal:
    """Block-tridiagonal blocks from the coloured JVPs `jv` `(colours nvar, rows, nvar)`.

    Block `K` holds nodes `g K + a`; its block against `K + shift` holds
    `d r[g K + a] / d x[g (K + shift) + b]`, read from the colour of column node `j`.
    """
    rows, nvar, g, colours = _layout(shape, bandwidth)
    m = rows // g
    kk, s, a, b = np.meshgrid(np.arange(m), np.arange(-1, 2), np.arange(g), np.arange(g),
                              indexing="ij")  # fmt: skip
    row = g * kk + a
    col = g * (kk + s) + b
    ok = (col >= 0) & (col < rows) & (np.abs(col - row) <= bandwidth)
    # [row node, colour, row comp, column comp]
    jvt = jnp.transpose(jv.reshape(colours, nvar, rows, nvar), (2, 0, 3, 1))
    blocks = jnp.where(ok[..., None, None], jvt[row, np.mod(col, colours)], 0.0)
    # [K, shift, a, b, i, j] -> [K, shift, (a, i), (b, j)]
    blocks = jnp.transpose(blocks, (0, 1, 2, 4, 3, 5)).reshape(m, 3, g * nvar, g * nvar)
    return BlockTridiagonal(lower=blocks[:, 0], diag=blocks[:, 1], upper=blocks[:, 2])


def _grid_layout(grid: tuple[int, int], reach: int):
    """The coloured seeds and sparsity of a flattened two-dimensional grid.

    `grid = (NX, NY)` nodes, node `(i, j)` at flat index `i NY + j`; an equation at a node
    involves the nodes of the cross `(i + d, j)`, `(i, j + d)`, `|d| <= reach`. Colour
    `(i mod m) m + (j mod m)`, `m = 2 reach + 1`: two nodes of one colour never lie in
    one cross (their offsets differ by at most `2 reach` in each index). Returns `(colour
    of each node, number of colours, rows, cols)`: the flat row and column nodes of every
    entry of the pattern.
    """
    nx, ny = grid
    m = 2 * reach + 1
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    colour = ((i % m) * m + j % m).ravel()
    offsets = (
        [(0, 0)]
        + [(d, 0) for d in range(-reach, reach + 1) if d]
        + [(0, d) for d in range(-reach, reach + 1) if d]
    )
    rows, cols = [], []
    for di, dj in offsets:
        ii, jj = i + di, j + dj
        ok = (ii >= 0) & (ii < nx) & (jj >= 0) & (jj < ny)
        rows.append((i * ny + j)[ok])
        cols.append((ii * ny + jj)[ok])
    return colour, m * m, np.concatenate(rows), np.concatenate(cols)


def _grid_seeds(shape, colour, colours, dtype) -> jax.Array:
    """Seeds `(colours nvar, rows, nvar)`: component `c` of the nodes of one colour."""
    rows, nvar = shape
    seeds = np.zeros((colours, nvar, rows, nvar))
    for comp in range(nvar):
        seeds[colour, comp, np.arange(rows), comp] = 1.0
    return jnp.asarray(seeds.reshape(colours * nvar, rows, nvar), dtype)


def _grid_blocks(jv, shape, g, colour, colours, rows_idx, cols_idx) -> BlockTridiagonal:
    """Block-tridiagonal blocks (`g` nodes each) of the pattern's entries only, from the
    coloured JVPs `jv` `(colours nvar, rows, nvar)` (scattered: the band's other entries
    are zero, never read from a JVP that carries another column of the same colour)."""
    rows, nvar = shape
    m = rows // g
    big_k, a, b = rows_idx // g, rows_idx % g, cols_idx % g
    shift = cols_idx // g - big_k + 1
    if np.any((shift < 0) | (shift > 2)):
        raise ValueError("the grid's stencil reaches beyond neighbouring blocks.")
    jvr = jv.reshape(colours, nvar, rows, nvar)  # [colour, column comp, row node, row comp]
    vals = jnp.swapaxes(jvr[colour[cols_idx], :, rows_idx, :], 1, 2)  # [entry, row, col comp]
    blocks = jnp.zeros((m, 3, g, nvar, g, nvar), jv.dtype)
    blocks = blocks.at[big_k, shift, a, :, b, :].set(vals).reshape(m, 3, g * nvar, g * nvar)
    return BlockTridiagonal(lower=blocks[:, 0], diag=blocks[:, 1], upper=blocks[:, 2])


def assemble_block_tridiagonal(
    lin: Callable[[jax.Array], jax.Array], shape: tuple[int, int], bandwidth: int, dtype: Any
) -> BlockTridiagonal:
    """Materialise a banded linear map on `(rows, nvar)` arrays by coloured JVPs.

    Parameters
    ----------
    lin : callable
        Linear map `dx -> dr`, both of shape `shape`; equation `i` may involve only nodes
        `|i - j| <= bandwidth` (entries outside the band are silently wrong, not detected).
    shape : tuple of int
        `(rows, nvar)`; `rows` a multiple of `max(bandwidth, 1)` (static).
    bandwidth : int
        Band half-width in nodes (static).
    dtype : dtype
        Floating dtype of the unknowns.

    Returns
    -------
    BlockTridiagonal
        Blocks of size `max(bandwidth, 1) nvar`.

    Raises
    ------
    ValueError
        If `bandwidth < 0` or `rows` is not a multiple of `max(bandwidth, 1)`.
    """
    jv = jax.vmap(lin)(_seeds(shape, bandwidth, dtype))
    return _band_blocks(jv, shape, bandwidth)


def coloured_jvps(
    lin: Callable, shape: tuple[int, int], n_border: int, bandwidth: int, dtype: Any, *,
    with_value: bool = False, grid: tuple[int, int] | None = None,
):  # fmt: skip
    """The coloured JVPs and border blocks of :func:`assemble_bordered` (arguments as there).

    Returns `(value, band, layout, b, c, d)`: `value` the map's value with `with_value`
    (else `None`); `band` the JVPs of the banded seeds, `(colours nvar, rows, nvar)`;
    `layout` :func:`_grid_layout`'s `(colour, colours, rows, cols)` with `grid` (else
    `None`); `b = dr/dp` and `c = (ds/dx)^T` of shape `(rows nvar, q)`, `d = ds/dp`.
    """
    if n_border < 1:
        raise ValueError(f"n_border must be >= 1; got {n_border!r}.")
    rows, nvar, _, _ = _layout(shape, bandwidth)
    layout = None
    if grid is not None:
        reach = bandwidth // grid[1]
        if grid[0] * grid[1] != rows or reach * grid[1] != bandwidth:
            raise ValueError(f"grid {grid} does not match rows {rows}, bandwidth {bandwidth}.")
        layout = _grid_layout(grid, reach)
        band = _grid_seeds(shape, layout[0], layout[1], dtype)
    else:
        band = _seeds(shape, bandwidth, dtype)
    nb = band.shape[0]
    eye = jnp.eye(n_border, dtype=dtype)
    seeds_x = jnp.concatenate([band, jnp.zeros((n_border, rows, nvar), dtype)])
    seeds_p = jnp.concatenate([jnp.zeros((nb, n_border), dtype), eye])
    value = None
    if with_value:
        value, (jv_r, jv_s) = jax.vmap(lin, out_axes=(None, 0))(seeds_x, seeds_p)
        tangent = lambda dx, dp: lin(dx, dp)[1]  # noqa: E731
    else:
        jv_r, jv_s = jax.vmap(lin)(seeds_x, seeds_p)
        tangent = lin
    b = jnp.moveaxis(jv_r[nb:], 0, -1).reshape(rows * nvar, n_border)
    d = jv_s[nb:].T  # d[i, j] = d s_i / d p_j
    # Transpose only the border rows of the (already linear) map: jax.vjp would differentiate
    # lin again and transpose the banded rows too, only for XLA to discard them.
    zeros = (jnp.zeros(shape, dtype), jnp.zeros(n_border, dtype))
    border_rows = jax.linear_transpose(lambda dx, dp: tangent(dx, dp)[1], *zeros)
    c_x, _ = jax.vmap(border_rows)(eye)
    c = jnp.moveaxis(c_x, 0, -1).reshape(rows * nvar, n_border)
    return value, jv_r[:nb], layout, b, c, d


def assemble_bordered(
    lin: Callable[[jax.Array, jax.Array], tuple[jax.Array, jax.Array]],
    shape: tuple[int, int],
    n_border: int,
    bandwidth: int,
    dtype: Any,
    *,
    with_value: bool = False,
    grid: tuple[int, int] | None = None,
) -> Bordered | tuple[Any, Bordered]:
    """Materialise a bordered banded linear map `(dx, dp) -> (dr, ds)` (see the module).

    Parameters
    ----------
    lin : callable
        Linear map; `dx, dr` of shape `shape` (banded as in
        :func:`assemble_block_tridiagonal`), `dp, ds` of shape `(n_border,)` (dense).
        With `with_value`, a JVP instead: `(dx, dp) -> (F, (dr, ds))`, `F` the value at
        the linearisation point (computed once, not once per seed).
    shape : tuple of int
        `(rows, nvar)` (static).
    n_border : int
        Number `q >= 1` of global unknowns and equations (static).
    bandwidth : int
        Band half-width in nodes (static).
    dtype : dtype
        Floating dtype of the unknowns.
    with_value : bool
        `lin` is a JVP; return `(F, system)`.
    grid : tuple of int, optional
        `(NX, NY)`: the rows are a flattened two-dimensional grid of `NX NY` nodes (node
        `(i, j)` at `i NY + j`) whose equations reach the cross `|d| <= reach` along each
        index, `bandwidth = reach NY` (static). `A` then comes from `(2 reach + 1)^2
        nvar` coloured JVPs (not `(2 bandwidth + 1) nvar`), blocks of `reach` grid lines.

    Returns
    -------
    Bordered or (pytree, Bordered)
        `A` from `(2 bandwidth + 1) nvar` coloured JVPs, `B` and `D` from `q` JVPs,
        `C` from `q` transposes of the border rows.

    Raises
    ------
    ValueError
        As :func:`assemble_block_tridiagonal`, or if `n_border < 1`.
    """
    value, band, layout, b, c, d = coloured_jvps(lin, shape, n_border, bandwidth, dtype,
                                                  with_value=with_value, grid=grid)  # fmt: skip
    if grid is not None:
        matrix = _grid_blocks(band, shape, max(bandwidth, 1), *layout)
    else:
        matrix = _band_blocks(band, shape, bandwidth)
    rows, nvar, g, _ = _layout(shape, bandwidth)
    m, k = rows // g, g * nvar
    b, c = b.reshape(m, k, n_border), c.reshape(m, k, n_border)
    system = Bordered(matrix=matrix, b=b, c=c, d=d)
    return (value, system) if with_value else system


@dataclasses.dataclass(frozen=True, eq=False)
class BorderedNewtonSolver:
    """The linear solver of a Newton step on unknowns `(x, p)`: `x` banded, `p` a border.

    `x` has shape `shape = (rows, nvar)`; `p` has `n_border` entries, or is a scalar
    with `scalar_border` (one global unknown). The :class:`~jaxbc._src.solvers.newton.
    LinearSolver` of :func:`~jaxbc._src.solvers.newton.newton_solve`: `assemble` builds
    `J` from the coloured JVPs of a linear map (a :func:`jax.linearize` result), `factor` factors
    `J - sigma D`, `D = |J_ii|` where `transient` (a `(rows, nvar)` 0/1 mask) is 1 (a
    backward-Euler step of `dx/dt = F` on those rows: pseudo-transient continuation;
    `sigma = 0` is Newton), and `substitute` solves with the factors, so one
    factorisation serves several right-hand sides or another program.
    """

    shape: tuple[int, int]
    n_border: int
    bandwidth: int
    transient: np.ndarray
    dtype: Any
    scalar_border: bool = False
    #: `(NX, NY)` for a flattened two-dimensional grid (:func:`assemble_bordered`'s `grid`)
    grid: tuple[int, int] | None = None

    def assemble(self, lin: Callable) -> Bordered:
        """`J` from the linear map `lin(t) = J t` at one point, `t = (dx, p)`."""

        def bordered(dx, dp):
            dr, ds = lin((dx, dp[0] if self.scalar_border else dp))
            return dr, (ds[None] if self.scalar_border else ds)

        return assemble_bordered(bordered, self.shape, self.n_border, self.bandwidth, self.dtype,
                                 grid=self.grid)  # fmt: skip

    def factor(self, system: Bordered, sigma) -> BorderedLU:
        """Factor `J - sigma D`."""
        a = system.matrix
        d = jnp.abs(jnp.diagonal(a.diag, axis1=1, axis2=2))
        d = d * jnp.asarray(self.transient, a.diag.dtype).reshape(d.shape)
        return bordered_factor(dataclasses.replace(system, matrix=shift_diagonal(a, sigma * d)))

    def substitute(self, factors: BorderedLU, rhs, *, transposable: bool = True):
        """Solve with `factor`'s output; linear in `rhs = (r, s)`, with an explicit
        transpose (:func:`bordered_substitute`)."""
        r, s = rhs
        s = s[None] if self.scalar_border else s
        dx, dp = bordered_substitute(factors, r, s, transposable=transposable)
        return dx, (dp[0] if self.scalar_border else dp)

    def substitute_step(self, factors: BorderedLU, rhs):
        """`substitute` for a Newton step, which is never transposed: the sweeps alone."""
        return self.substitute(factors, rhs, transposable=False)
