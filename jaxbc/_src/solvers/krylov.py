r"""A matrix-free Krylov solver for the Newton steps of a scene on a two-dimensional grid.

The unknowns are those of :class:`~jaxbc._src.solvers.banded.BorderedNewtonSolver` with a
`grid`: `NX x NY` nodes of `nvar` components (node `(i, j)` at flat index `i NY + j`),
whose equations reach the cross `(i + d, j)`, `(i, j + d)`, `|d| <= reach`, and `q` global
unknowns with as many global equations (the border)::

    [ A    B ] [x]   [r]
    [ C^T  D ] [p] = [s]

`assemble` keeps `A` as a stencil, one `nvar x nvar` coefficient block per node and offset
of the cross (from the same `(2 reach + 1)^2 nvar` coloured JVPs as the direct solver,
:func:`~jaxbc._src.solvers.banded.coloured_jvps`), so that a product costs `O(NX NY)`.
`factor` builds the preconditioner from the line structure: `A` with only the couplings
two grid lines apart dropped (those of the second-order one-sided wall gradients and the
symmetry rows), a block tridiagonal of one grid line per block (blocks of `NY nvar`, the
neighbour blocks node to node), factored directly
(:func:`~jaxbc._src.solvers.banded.bordered_factor` with `coupling`, the border by its
Schur complement): `O(NX NY^3)`, a tenth of the flops of the two-line blocks the exact
Jacobian needs. Dropping every coupling across lines instead (`O(NX NY)`) left GMRES
stalled on a 32 x 32 duct (docs/duct.md). `substitute` solves by
restarted GMRES (:func:`jax.scipy.sparse.linalg.gmres`) preconditioned by that, wrapped
in :func:`jax.lax.custom_linear_solve` whose transpose is GMRES on the transposed stencil
with the transposed preconditioner (reverse-mode implicit derivatives). The Newton steps
(`substitute_step`) are solved to a looser relative tolerance than the derivatives: the
loop's convergence test is on the residual itself, so an inexact step only costs a step.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxbc._src.domain import nan_where
from jaxbc._src.pytree import pytree
from jaxbc._src.solvers import banded

__all__ = ["GridKrylovSolver", "Stencil", "StencilPreconditioner"]


@pytree
class Stencil:
    """A bordered stencil matrix: `coef[o, i, j]` the `nvar x nvar` block of `d r[i, j] /
    d x[(i, j) + offset o]` (:func:`_offsets`), `b, c` of shape `(NX NY nvar, q)`, `d`
    `(q, q)`."""

    coef: jax.Array
    b: jax.Array
    c: jax.Array
    d: jax.Array


@pytree
class StencilPreconditioner:
    """The stencil of `J - sigma D` (for products) and the bordered factors of its line
    preconditioner (:class:`~jaxbc._src.solvers.banded.BorderedLU`, one block a line)."""

    stencil: Stencil
    lines: banded.BorderedLU


def _offsets(reach: int) -> list[tuple[int, int]]:
    """The cross: `(0, 0)`, then `(d, 0)`, then `(0, d)`, `0 < |d| <= reach`."""
    span = [d for d in range(-reach, reach + 1) if d]
    return [(0, 0)] + [(d, 0) for d in span] + [(0, d) for d in span]


def _shifted(x: jax.Array, di: int, dj: int, reach: int) -> jax.Array:
    """`x[i + di, j + dj]` on the grid, zero outside (`x` of shape `(NX, NY, ...)`)."""
    nx, ny = x.shape[:2]
    pad = jnp.pad(x, [(reach, reach), (reach, reach)] + [(0, 0)] * (x.ndim - 2))
    return pad[reach + di : reach + di + nx, reach + dj : reach + dj + ny]


@dataclasses.dataclass(frozen=True, eq=False)
class GridKrylovSolver:
    """The linear solver of a Newton step on a two-dimensional grid, matrix-free (see the
    module): the protocol of :class:`~jaxbc._src.solvers.newton.LinearSolver`, the
    unknowns and `transient` mask of :class:`~jaxbc._src.solvers.banded.
    BorderedNewtonSolver` with its `grid` and `bandwidth = reach NY`.

    `tol`: the relative residual of the solves that give derivatives (default `eps^0.7`
    of `dtype`: `1e-11` in float64); `step_tol`: that of the Newton steps; `restart`:
    the Krylov dimension between restarts; `max_restarts`: the limit on restarts.
    """

    shape: tuple[int, int]
    n_border: int
    bandwidth: int
    transient: np.ndarray
    dtype: Any
    grid: tuple[int, int]
    tol: float | None = None
    step_tol: float = 1e-6
    restart: int = 40
    max_restarts: int = 25

    @property
    def reach(self) -> int:
        return self.bandwidth // self.grid[1]

    def assemble(self, lin) -> Stencil:
        """`J` as a stencil from the linear map `lin(t) = J t`, `t = (dx, p)`."""
        nx, ny = self.grid
        nvar = self.shape[1]
        _, band, layout, b, c, d = banded.coloured_jvps(
            lambda dx, dp: lin((dx, dp)), self.shape, self.n_border, self.bandwidth,
            self.dtype, grid=self.grid,
        )  # fmt: skip
        colour = layout[0].reshape(nx, ny)
        jvr = band.reshape(layout[1], nvar, nx, ny, nvar)  # [colour, col comp, i, j, row comp]
        i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
        coef = []
        for di, dj in _offsets(self.reach):
            ii, jj = i + di, j + dj
            inside = (ii >= 0) & (ii < nx) & (jj >= 0) & (jj < ny)
            col = colour[np.clip(ii, 0, nx - 1), np.clip(jj, 0, ny - 1)]
            vals = jnp.transpose(jvr[col, :, i, j, :], (0, 1, 3, 2))  # [i, j, row, col]
            coef.append(jnp.where(inside[..., None, None], vals, 0.0))
        return Stencil(coef=jnp.stack(coef), b=b, c=c, d=d)

    def _apply(self, stencil: Stencil, v: jax.Array) -> jax.Array:
        """`[A B; C^T D] v`, `v` flat."""
        nx, ny = self.grid
        n = nx * ny * self.shape[1]
        x, p = v[:n].reshape(nx, ny, -1), v[n:]
        y = sum(
            jnp.einsum("ijab,ijb->ija", coef, _shifted(x, di, dj, self.reach))
            for coef, (di, dj) in zip(stencil.coef, _offsets(self.reach), strict=True)
        )
        return jnp.concatenate([y.ravel() + stencil.b @ p, stencil.c.T @ v[:n] + stencil.d @ p])

    def factor(self, system: Stencil, sigma) -> StencilPreconditioner:
        """The line preconditioner of `J - sigma D` (and that matrix, for products)."""
        nx, ny = self.grid
        nvar = self.shape[1]
        diag = jnp.abs(jnp.diagonal(system.coef[0], axis1=-2, axis2=-1))
        shift = sigma * diag * jnp.asarray(self.transient, diag.dtype).reshape(diag.shape)
        eye = jnp.eye(nvar, dtype=diag.dtype)
        coef = system.coef.at[0].add(-shift[..., None, :] * eye)
        stencil = dataclasses.replace(system, coef=coef)
        # one block per grid line i: the line's own couplings (along j, exact) and those to
        # the neighbouring lines (offsets (+-1, 0)); the couplings two lines away (only the
        # second-order wall and symmetry rows have them) are left to the Krylov iteration
        blocks = {off: jnp.zeros((nx, ny, nvar, ny, nvar), diag.dtype)
                  for off in (-1, 0, 1)}  # fmt: skip
        j = np.arange(ny)
        for o, (di, dj) in enumerate(_offsets(self.reach)):
            if abs(di) > 1:
                continue
            cols = j + dj
            ok = (cols >= 0) & (cols < ny)
            vals = coef[o][:, j[ok]]  # [i, j, row comp, col comp]
            blocks[di] = blocks[di].at[:, j[ok], :, cols[ok], :].set(jnp.swapaxes(vals, 0, 1))
        k = ny * nvar
        matrix = banded.BlockTridiagonal(*(blocks[d].reshape(nx, k, k) for d in (-1, 0, 1)))
        q = self.n_border
        lines = banded.bordered_factor(banded.Bordered(
            matrix=matrix, b=system.b.reshape(nx, k, q), c=system.c.reshape(nx, k, q),
            d=system.d,
        ), coupling=nvar)  # fmt: skip
        return StencilPreconditioner(stencil=stencil, lines=lines)

    def _precondition(self, factors: StencilPreconditioner, v):
        """The preconditioner's solve: the block-tridiagonal line matrix, bordered."""
        return banded._bordered_solve(factors.lines, v)

    def _gmres(self, matvec, precondition, b, tol, checked=False):
        # relative to the preconditioned right-hand side, the norm GMRES minimises here
        atol = tol * jnp.linalg.norm(precondition(b))
        x, _ = jax.scipy.sparse.linalg.gmres(matvec, b, tol=0.0, atol=atol,
                                             restart=self.restart, maxiter=self.max_restarts,
                                             M=precondition)  # fmt: skip
        if checked:
            # GMRES reports no failure: a derivative whose solve ran out of restarts is NaN,
            # not a plausible number (a Newton step needs no such check: its residual decides)
            left = jnp.linalg.norm(precondition(matvec(x) - b))
            x = nan_where(~(left <= 10.0 * atol), x)
        return x

    def _solve(self, factors: StencilPreconditioner, rhs, tol, transposable):
        r, s = rhs
        b = jnp.concatenate([r.ravel(), s])
        apply = lambda v: self._apply(factors.stencil, v)  # noqa: E731
        precondition = lambda v: self._precondition(factors, v)  # noqa: E731
        if transposable:
            zero = jnp.zeros_like(b)
            apply_t = lambda v: jax.linear_transpose(apply, zero)(v)[0]  # noqa: E731
            precondition_t = lambda v: jax.linear_transpose(precondition, zero)(v)[0]  # noqa: E731
            out = jax.lax.custom_linear_solve(
                apply, b,
                lambda _, v: self._gmres(apply, precondition, v, tol, checked=True),
                lambda _, v: self._gmres(apply_t, precondition_t, v, tol, checked=True),
            )  # fmt: skip
        else:
            out = self._gmres(apply, precondition, b, tol)
        n = r.size
        return out[:n].reshape(r.shape), out[n:]

    def substitute(self, factors: StencilPreconditioner, rhs):
        """Solve `J dx = rhs`, `rhs = (r, s)`, to `tol`; linear in `rhs`, transposable."""
        tol = jnp.finfo(self.dtype).eps ** 0.7 if self.tol is None else self.tol
        return self._solve(factors, rhs, tol, True)

    def substitute_step(self, factors: StencilPreconditioner, rhs):
        """A Newton step's solve, to `step_tol` (never transposed)."""
        tol = max(self.step_tol, float(jnp.finfo(self.dtype).eps ** 0.7))
        return self._solve(factors, rhs, tol, False)
