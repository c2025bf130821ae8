r"""Steady, fully developed gas–solid upflow in a rectangular duct with Johnson–Jackson walls.

The riser's model (:mod:`jaxbc._src.solvers.riser`, Sinclair & Jackson, AIChE J. 35 (1989)
1473–1486) on a cross-section `2a x 2b` (`|x| <= a`, `|y| <= b`, `z` up), every field a
function of `(x, y)`::

    gas:     0 = -eps dp/dz + div(eps mu_g grad v_g) - beta (v_g - v_s) - eps rho_g g
    solids:  0 = -alpha dp/dz + div(mu_s grad v_s) + beta (v_g - v_s) - alpha rho_p g
    section: P(alpha, Theta) uniform (cross-plane solids momentum, no secondary flow)
    energy:  0 = div(kappa grad Theta) + mu_s |grad v_s|^2 - gamma - 3 beta Theta

with the riser's closures, drag laws and operating modes (fluxes given and `dp/dz` solved
for, or `dp/dz` given). Gas: no slip on the four walls. Solids: on every wall face the
Johnson–Jackson conditions (Eq. 28–31) with that face's own slip, `Theta` and so its own
`phi` (Eq. 41–46 or a constant)::

    -mu_s dv_s/dn = S(v_s),   -kappa dTheta/dn = -(v_s S - D)      (n the outward normal)

one :class:`~jaxbc._src.solvers.walls.Wall` for the `x` walls (`x = +-a`) and one for the
`y` walls (`y = +-b`): two materials may meet at a corner.

Discretisation: finite volumes, cell-centred, uniform cells `h_x x h_y`; nodes are the
cells and the faces on the boundary of the solved region (`(n_x + 2) x (n_y + 2)`, the four
corner nodes carrying only the mean of their neighbouring faces). Face fluxes: the
arithmetic mean of the two cells' coefficients times the centred difference; at a wall, the
wall-face coefficient times the second-order one-sided gradient `(8 f_w - 9 f_1 + f_2)/(3h)`
(`f_1, f_2` the first two cells); at a symmetry plane no flux, and its face row the
second-order zero-gradient value `f_s = (9 f_1 - f_2)/8`. Shear production in a cell is the
sum over its faces of `tau_f (v_f - v_i) A_f / V` (`v_f` the face velocity), so the discrete
balances of the section telescope (:func:`duct_budgets`)::

    A (-dp/dz) = sum_cells V (eps rho_g + alpha rho_p) g + sum_wall faces L_f (tau_g,f + S_f)

Section (:func:`solve_duct`'s `section`): `"quarter"` (`0 <= x <= a`, `0 <= y <= b`,
symmetry planes at `x = 0` and `y = 0`), `"half"` (`|x| <= a`, `0 <= y <= b`) or `"full"`;
the walls are symmetric, so every section gives the same flow (to rounding).

Unknowns `(v_g, v_s, log Theta, logit(alpha/alpha_max))` on the nodes, flattened `i N_y +
j`, and the border `[log P(, dp/dz)]`; lengths in units of `a`, densities `rho_p`,
velocities `sqrt(g a)`. Rows scaled as the riser's (each cell row by the magnitudes of its
terms); converged when every row lies within `tol` of its rounding-error bound. The
Jacobian is bordered and banded in the flattened grid (bandwidth `2 N_y` nodes), assembled
from `25 x 4 + q` coloured JVPs of one :func:`jax.linearize`; each Newton step solved
either directly, a block tridiagonal of two grid lines per block
(:mod:`jaxbc._src.solvers.banded`, `O(N_x N_y^3)`), or by GMRES preconditioned by the
block tridiagonal of single grid lines (:mod:`jaxbc._src.solvers.krylov`: its
factorisation `O(N_x N_y^3)` with a tenth of the direct one's flops, each Krylov iteration
`O(N_x N_y^2)`); `solve_duct(linear_solver=...)` chooses, by grid size by default
(:data:`KRYLOV_FROM`).

The scene is a :class:`~jaxbc._src.solvers.driver.Problem` (`_Duct`) solved by
:func:`~jaxbc._src.solvers.driver.solve`: checks, dtype, tolerance, compiled programs,
`throw`, implicit derivatives with respect to every input; its start strategies are the
driver's hooks (`prepare`: a half or full section from the quarter mirrored, `dp/dz` given
from the probe flow; `retry`: a failed default start from a coarse grid's solution).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxbc._src.domain import check_choice
from jaxbc._src.pytree import pytree
from jaxbc._src.solvers import banded, krylov
from jaxbc._src.solvers.closures import Material, dissipation_rate, lun_closures
from jaxbc._src.solvers.driver import ConvergenceError, Problem, Solution, solve
from jaxbc._src.solvers.riser import (
    Gas,
    _cell_sources,
    _homogeneous,
    _probe_gas_flux,
    _scales,
    _specs,
    _state,
    _step_size,
    drag_coefficient,
)
from jaxbc._src.solvers.walls import (
    Wall,
    check_specs,
    check_wall,
    control_specs,
    wall_dissipations,
    wall_specularities,
    wall_terms,
)

__all__ = [
    "KRYLOV_FROM",
    "LINEAR_SOLVERS",
    "SECTIONS",
    "DuctConvergenceError",
    "DuctFlow",
    "DuctSolution",
    "duct_budgets",
    "solve_duct",
]

SECTIONS = ("quarter", "half", "full")
"""The parts of the section `DuctFlow(section=...)` solves: `"quarter"` (symmetry planes at
`x = 0` and `y = 0`), `"half"` (at `y = 0`: two different walls) and `"full"`.

Value: `('quarter', 'half', 'full')`."""


@pytree
class DuctFlow:
    """Duct and operating point; give exactly one of `pressure_gradient` and `gas_flux`.

    Parameters
    ----------
    half_width_x : float
        Half-width `a` of the duct along `x` (the `x` walls at `x = +-a`), m.
    half_width_y : float
        Half-width `b` along `y` (the `y` walls at `y = +-b`), m.
    solids_flux : float
        Cross-section mean solids mass flux `W_s > 0`, kg/m^2/s (upward).
    pressure_gradient : float, optional
        `dp/dz < 0` in Pa/m (given); the gas flux is then an output.
    gas_flux : float, optional
        Cross-section mean gas mass flux `W_g > 0`, kg/m^2/s; `dp/dz` is then solved for.
    gravity : float
        `g > 0`, m/s^2.

    Raises
    ------
    ValueError
        Never on construction: :func:`solve_duct` raises it for concrete fields out of range
        (naming the field and its range) and for both or neither of `pressure_gradient`
        and `gas_flux`.
    """

    half_width_x: Any = 0.015
    half_width_y: Any = 0.015
    solids_flux: Any = 20.0
    pressure_gradient: Any = None
    gas_flux: Any = None
    gravity: Any = 9.81

    @property
    def mode(self) -> str:
        """`"pressure"` (`dp/dz` given) or `"fluxes"` (`dp/dz` solved for)."""
        return "fluxes" if self.pressure_gradient is None else "pressure"

    @property
    def length(self) -> Any:
        """The length unit, `a`."""
        return self.half_width_x


@pytree
class DuctSolution(Solution):
    """Converged duct fields (SI units) on the solved part of the section.

    Cell fields have shape `(n_x, n_y)` (index `[i, j]` at `(x[i], y[j])`). Wall-face fields
    have a leading axis over the solved walls of a family: the `x` walls `[x = +a]` (sections
    "quarter") or `[x = -a, x = +a]` ("half", "full"), each with `n_y` faces; the `y` walls
    `[y = +b]` ("quarter", "half") or `[y = -b, y = +b]` ("full"), each with `n_x` faces.
    Stresses are those the phases exert on the wall, upward positive. When not converged
    every field but `x`, `y` is NaN.

    Parameters
    ----------
    x : jax.Array
        Cell centres along `x`, m, shape `(n_x,)`.
    y : jax.Array
        Cell centres along `y`, m, shape `(n_y,)`.
    gas_velocity, solids_velocity : jax.Array
        `v_g`, `v_s` in the cells, m/s, shape `(n_x, n_y)`.
    theta : jax.Array
        Granular temperature, m^2/s^2, shape `(n_x, n_y)`.
    alpha : jax.Array
        Solids volume fraction, shape `(n_x, n_y)`.
    solids_flux_profile : jax.Array
        `rho_p alpha v_s`, kg/m^2/s, shape `(n_x, n_y)`.
    x_wall_slip, x_wall_theta, x_wall_alpha, x_wall_phi : jax.Array
        On the `x` walls' faces: `v_s`, `Theta`, `alpha` and the specularity `phi`, shape
        `(walls, n_y)`.
    x_wall_solids_stress, x_wall_gas_stress : jax.Array
        `S` (Eq. 30) and `-eps mu_g dv_g/dn` on the `x` walls' faces, Pa, `(walls, n_y)`.
    y_wall_slip, y_wall_theta, y_wall_alpha, y_wall_phi : jax.Array
        The same on the `y` walls, shape `(walls, n_x)`.
    y_wall_solids_stress, y_wall_gas_stress : jax.Array
        The same on the `y` walls, Pa, shape `(walls, n_x)`.
    pressure_gradient : jax.Array
        `dp/dz` (given or solved), Pa/m, shape `()`.
    solids_pressure : jax.Array
        The uniform solids pressure `P`, Pa, shape `()`.
    gas_flux, solids_flux : jax.Array
        Cross-section mean mass fluxes, kg/m^2/s, shape `()`.
    converged, iterations, residual, result : jax.Array
        The Newton outcome (:class:`~jaxbc._src.solvers.driver.Solution`).

    Raises
    ------
    ValueError
        Never: the fields are not checked.
    """

    x: jax.Array
    y: jax.Array
    gas_velocity: jax.Array
    solids_velocity: jax.Array
    theta: jax.Array
    alpha: jax.Array
    solids_flux_profile: jax.Array
    x_wall_slip: jax.Array
    x_wall_theta: jax.Array
    x_wall_alpha: jax.Array
    x_wall_phi: jax.Array
    x_wall_solids_stress: jax.Array
    x_wall_gas_stress: jax.Array
    y_wall_slip: jax.Array
    y_wall_theta: jax.Array
    y_wall_alpha: jax.Array
    y_wall_phi: jax.Array
    y_wall_solids_stress: jax.Array
    y_wall_gas_stress: jax.Array
    pressure_gradient: jax.Array
    solids_pressure: jax.Array
    gas_flux: jax.Array
    solids_flux: jax.Array


class DuctConvergenceError(ConvergenceError):
    """Raised with `throw=True` when the duct solve fails: a :class:`ConvergenceError`.

    Parameters
    ----------
    message : str
        The scene, the result code and its explanation.
    result : RESULTS
        Why.
    solution : DuctSolution or None
        The flagged, NaN-filled solution (`None` when raised inside a compiled program).

    Attributes
    ----------
    result : RESULTS
        As given.
    solution : DuctSolution or None
        As given.
    """


# ----------------------------------------------------------------------------------------------
# Geometry: one axis of the grid, in units of a


@dataclasses.dataclass(frozen=True)
class _Axis:
    """One axis: `n` cells of width `h` from `lo` (a wall face, or a symmetry plane at 0)."""

    n: int
    h: float
    lo: float
    lo_wall: bool

    @classmethod
    def make(cls, n: int, half: Any, full: bool) -> _Axis:
        return cls(n, (2.0 if full else 1.0) * half / n, -half if full else 0.0 * half, full)

    def centres(self, dtype):
        return self.lo + (jnp.arange(self.n, dtype=dtype) + 0.5) * self.h

    def nodes(self, dtype):  # low face, cells, high face
        hi = self.lo + self.n * self.h
        return jnp.concatenate([jnp.stack([self.lo]), self.centres(dtype), jnp.stack([hi])])

    @property
    def walls(self) -> tuple[int, ...]:
        """Node indices (0 or -1) of this axis' wall faces, low first."""
        return (0, -1) if self.lo_wall else (-1,)


def _along(a, axis):
    """`a` with `axis` first and the other axis restricted to its cells."""
    a = jnp.moveaxis(a, axis, 0)
    return a[:, 1:-1]


def _outward(f, side):
    """The outward gradient at a wall face times `3h`: `8 f_w - 9 f_1 + f_2` (`side` 0 low,
    -1 high, `f` along the axis first)."""
    if side == 0:
        return 8.0 * f[0] - 9.0 * f[1] + f[2]
    return 8.0 * f[-1] - 9.0 * f[-2] + f[-3]


def _flux(coef, f, axis, ax: _Axis, absolute=False):
    """`coef df/dx_axis` on the `n + 1` faces of `axis` for every cell line of the other axis
    (shape `(n + 1, m)` along `axis`); `absolute`: the same stencil on `|f|` with `|weights|`
    (the magnitudes the flux cancels from, for the rounding-error bound)."""
    c, v = _along(coef, axis), _along(f, axis)
    if absolute:
        v = jnp.abs(v)
    cc, fc = c[1:-1], v[1:-1]
    d = (fc[1:] + fc[:-1]) if absolute else (fc[1:] - fc[:-1])
    inner = 0.5 * (cc[1:] + cc[:-1]) * d / ax.h

    def wall(side, sign):
        if absolute:
            i1, i2 = (1, 2) if side == 0 else (-2, -3)
            return c[side] * (8.0 * v[side] + 9.0 * v[i1] + v[i2]) / (3.0 * ax.h)
        return sign * c[side] * _outward(v, side) / (3.0 * ax.h)

    high = wall(-1, 1.0)
    low = wall(0, -1.0) if ax.lo_wall else jnp.zeros_like(high)
    return jnp.moveaxis(jnp.concatenate([low[None], inner, high[None]]), 0, axis)


def _divergence(fx, fy, hx, hy):
    return (fx[1:] - fx[:-1]) / hx + (fy[:, 1:] - fy[:, :-1]) / hy


def _magnitude(fx, fy, hx, hy):
    """The magnitudes a divergence cancels from (per unit volume)."""
    ax, ay = jnp.abs(fx), jnp.abs(fy)
    return (ax[1:] + ax[:-1]) / hx + (ay[:, 1:] + ay[:, :-1]) / hy


def _face_values(v, axis, ax: _Axis):
    """`v` on the `n + 1` faces of `axis` (wall or symmetry node at the ends)."""
    w = _along(v, axis)
    low = w[0] if ax.lo_wall else w[1]
    inner = 0.5 * (w[2:-1] + w[1:-2])
    return jnp.moveaxis(jnp.concatenate([low[None], inner, w[-1][None]]), 0, axis)


def _production(tx, ty, vs, ax: _Axis, ay: _Axis, absolute=False):
    """Shear production per unit volume, `sum_f tau_f (v_f - v_i) A_f / V` (telescoping)."""
    vc = vs[1:-1, 1:-1]
    vfx, vfy = _face_values(vs, 0, ax), _face_values(vs, 1, ay)
    if absolute:
        t, a = jnp.abs, jnp.abs
        px = jnp.abs(tx[1:]) * (a(vfx[1:]) + a(vc)) + jnp.abs(tx[:-1]) * (a(vc) + a(vfx[:-1]))
        py = t(ty[:, 1:]) * (a(vfy[:, 1:]) + a(vc)) + t(ty[:, :-1]) * (a(vc) + a(vfy[:, :-1]))
    else:
        px = tx[1:] * (vfx[1:] - vc) + tx[:-1] * (vc - vfx[:-1])
        py = ty[:, 1:] * (vfy[:, 1:] - vc) + ty[:, :-1] * (vc - vfy[:, :-1])
    return px / ax.h + py / ay.h


# ----------------------------------------------------------------------------------------------
# The wall faces: x walls (n_y faces each), then y walls (n_x faces each)


def _wall_faces(a, ax: _Axis, ay: _Axis):
    """Node values `a` `(NX, NY)` on every wall face, x walls first (low before high)."""
    xs = [a[s, 1:-1] for s in ax.walls]
    ys = [a[1:-1, s] for s in ay.walls]
    return jnp.concatenate(xs + ys)


def _face_walls(ax: _Axis, ay: _Axis) -> np.ndarray:
    """The wall of each face of :func:`_wall_faces`: 0 the x walls, 1 the y walls."""
    return np.concatenate([np.zeros(len(ax.walls) * ay.n, int), np.ones(len(ay.walls) * ax.n, int)])


def _outward_gradients(f, ax: _Axis, ay: _Axis):
    """`df/dn` (outward) on every wall face, in the order of :func:`_wall_faces`."""
    xs = [_outward(_along(f, 0), s) / (3.0 * ax.h) for s in ax.walls]
    ys = [_outward(_along(f, 1), s) / (3.0 * ay.h) for s in ay.walls]
    return jnp.concatenate(xs + ys)


def _outward_spread(f, ax: _Axis, ay: _Axis):
    """`(8 |f_w| + 9 |f_1| + |f_2|)/(3h)` on every wall face (rounding of the gradient)."""

    def one(v, s, h):
        v = jnp.abs(v)
        inner = (v[1], v[2]) if s == 0 else (v[-2], v[-3])
        return (8.0 * v[s] + 9.0 * inner[0] + inner[1]) / (3.0 * h)

    xs = [one(_along(f, 0), s, ax.h) for s in ax.walls]
    ys = [one(_along(f, 1), s, ay.h) for s in ay.walls]
    return jnp.concatenate(xs + ys)


def _set_faces(r, rows, ax: _Axis, ay: _Axis):
    """Write the wall-face rows (order of :func:`_wall_faces`) into the node array `r`."""
    k = 0
    for s in ax.walls:
        r = r.at[s, 1:-1].set(rows[k : k + ay.n])
        k += ay.n
    for s in ay.walls:
        r = r.at[1:-1, s].set(rows[k : k + ax.n])
        k += ax.n
    return r


def _combine(terms, absolute):
    """`sum w_k f_k`, or with `absolute` `sum |w_k| |f_k|` (its rounding magnitude)."""
    if absolute:
        return sum(abs(w) * jnp.abs(f) for w, f in terms)
    return sum(w * f for w, f in terms)


def _symmetry_rows(x, ax: _Axis, ay: _Axis, absolute=False):
    """Zero-gradient rows `f_s - (9 f_1 - f_2)/8` of the symmetry faces, `(where, rows)`."""
    out = []
    if not ax.lo_wall:
        m = slice(1, -1)
        out.append(((0, m), _combine([(1.0, x[0, m]), (-9 / 8, x[1, m]), (1 / 8, x[2, m])],
                                     absolute)))  # fmt: skip
    if not ay.lo_wall:
        m = slice(1, -1)
        out.append(((m, 0), _combine([(1.0, x[m, 0]), (-9 / 8, x[m, 1]), (1 / 8, x[m, 2])],
                                     absolute)))  # fmt: skip
    return out


def _corner_rows(x, absolute=False):
    """Each corner node the mean of its two neighbouring face nodes (it enters nothing)."""
    out = []
    for ci in (0, -1):
        for cj in (0, -1):
            di, dj = (1 if ci == 0 else -2), (1 if cj == 0 else -2)
            terms = [(1.0, x[ci, cj]), (-0.5, x[di, cj]), (-0.5, x[ci, dj])]
            out.append(((ci, cj), _combine(terms, absolute)))
    return out


# ----------------------------------------------------------------------------------------------
# Residual


def _fields(x, mat, ug, ax: _Axis, ay: _Axis):
    """Node states, closures, face fluxes and cell sources' ingredients."""
    nx, ny = ax.n + 2, ay.n + 2
    vg, vs, th, al = (a.reshape(nx, ny) for a in _state(x, mat))
    bulk = lun_closures(al, th, mat)
    mu_g = (1.0 - al) * ug.mu
    flux = lambda coef, f: (_flux(coef, f, 0, ax), _flux(coef, f, 1, ay))  # noqa: E731
    tg, ts, kq = flux(mu_g, vg), flux(bulk.viscosity, vs), flux(bulk.conductivity, th)
    return dict(vg=vg, vs=vs, th=th, al=al, bulk=bulk, mu_g=mu_g, tg=tg, ts=ts,
                q=(-kq[0], -kq[1]), cells=(slice(1, -1), slice(1, -1)))  # fmt: skip


def _walls_at(f, mat, walls, ax, ay):
    """`(S, D, phi, slip)` on every wall face and the outward gradients there."""
    at = lambda a: _wall_faces(a, ax, ay)  # noqa: E731
    dvs = _outward_gradients(f["vs"], ax, ay)
    faces = _face_walls(ax, ay)
    s, d = wall_terms(walls, at(f["vs"]), at(f["th"]), at(f["al"]), -dvs, mat,
                      contact=at(f["bulk"].contact), faces=faces)  # fmt: skip
    return s, d, dvs


def _energy_scale(f, vw, s, d, ax, ay):
    """The scale of a wall face's energy row (Eq. 28), `|v S| + D + kappa_w Theta_w` (units
    of `a`): the wall's terms and a conductive flux, not the row's own gradient. Scaled by
    `|q_n| + |v S| + D` the row is `1` wherever `q_n <= 0` and `S = 0` (`phi = 0`, `mu = 0`),
    whatever the unknowns: a flat row, a singular Jacobian (five zero singular values on 8^2
    cells) and a stalled Newton; nearly so where `S` is small."""
    at = lambda a: _wall_faces(a, ax, ay)  # noqa: E731
    return jnp.abs(vw * s) + d + at(f["bulk"].conductivity) * at(f["th"])


def _residual(xp, mat, ug, walls, targets, dpdz_given, n_border, ax, ay, area):
    x, p = xp
    logp = p[0]
    dpdz = p[1] if n_border == 2 else dpdz_given
    f = _fields(x, mat, ug, ax, ay)
    c = f["cells"]
    src_g, src_s, sink, damp, _ = _cell_sources(f, mat, ug, dpdz)
    hx, hy = ax.h, ay.h
    al_c = f["al"][c]
    drag = jnp.abs(src_s + al_c * (dpdz + 1.0))
    m_g = _magnitude(*f["tg"], hx, hy) + (1.0 - al_c) * (jnp.abs(dpdz) + ug.rho) + drag
    m_s = _magnitude(*f["ts"], hx, hy) + al_c * (jnp.abs(dpdz) + 1.0) + drag
    mom_g = (_divergence(*f["tg"], hx, hy) + src_g) / m_g
    mom_s = (_divergence(*f["ts"], hx, hy) + src_s) / (m_s + drag)
    prod = _production(*f["ts"], f["vs"], ax, ay)
    energy = -_divergence(*f["q"], hx, hy) + prod - (sink + damp)
    e_cell = _magnitude(*f["q"], hx, hy) + jnp.abs(prod) + sink + damp
    log_p = jnp.log(f["bulk"].pressure) - logp
    cell = jnp.stack([mom_g, mom_s, energy / e_cell, log_p[c]], axis=-1)

    # wall faces: gas no slip, Eq. 31 and Eq. 28 with the face's own S and D, uniform P
    at = lambda a: _wall_faces(a, ax, ay)  # noqa: E731
    s, d, dvs = _walls_at(f, mat, walls, ax, ay)
    coef_s, coef_k = at(f["bulk"].viscosity), at(f["bulk"].conductivity)
    tau_n = coef_s * dvs
    q_n = -coef_k * _outward_gradients(f["th"], ax, ay)
    vw = at(f["vs"])
    wall_rows = jnp.stack(
        [at(f["vg"]), tau_n + s, (-q_n - (vw * s - d)) / _energy_scale(f, vw, s, d, ax, ay),
         at(log_p)], axis=-1,
    )  # fmt: skip
    r = jnp.zeros(f["vg"].shape + (4,), x.dtype)
    x3 = x.reshape(r.shape)
    for where, row in _symmetry_rows(x3, ax, ay) + _corner_rows(x3):
        r = r.at[where].set(row)
    r = r.at[1:-1, 1:-1].set(cell)
    r = _set_faces(r, wall_rows, ax, ay)
    ws, wg = _fluxes_mean(f, ug, ax, ay, area)
    border = [ws / targets[0] - 1.0]
    if n_border == 2:
        border.append(wg / targets[1] - 1.0)
    aux = dict(f, cells=None, tau_n=tau_n, q_n=q_n, s=s, d=d, prod=prod, m_g=m_g, m_s=m_s + drag,
               e_cell=e_cell)  # fmt: skip
    del aux["cells"]
    return (r.reshape(x.shape), jnp.stack(border)), aux


def _fluxes_mean(f, ug, ax, ay, area):
    """Section-mean solids and gas mass fluxes (units rho_p U), midpoint rule."""
    c = f["cells"]
    al, vs, vg = f["al"][c], f["vs"][c], f["vg"][c]
    vol = ax.h * ay.h / area
    return vol * jnp.sum(al * vs), vol * jnp.sum(ug.rho * (1.0 - al) * vg)


_ROUNDING = 4.0  # safety factor on the first-order rounding-error bound (as the riser's)


def _noise(xp, f, ug, targets, n_border, ax, ay, area):
    """A bound on the rounding error of every residual entry (the riser's, in two
    dimensions): machine epsilon times the magnitudes each entry cancels from."""
    x, _ = xp
    eps = jnp.finfo(x.dtype).eps
    f = dict(f, cells=(slice(1, -1), slice(1, -1)))
    c = f["cells"]
    hx, hy = ax.h, ay.h

    def spread(coef, v):
        return _magnitude(_flux(coef, v, 0, ax, True), _flux(coef, v, 1, ay, True), hx, hy)

    e_g = spread(f["mu_g"], f["vg"])
    e_s = spread(f["bulk"].viscosity, f["vs"])
    e_q = spread(f["bulk"].conductivity, f["th"])
    e_prod = _production(*f["ts"], f["vs"], ax, ay, absolute=True)
    logp = jnp.abs(jnp.log(f["bulk"].pressure)) + 1.0
    cell = jnp.stack([e_g / f["m_g"] + 1.0, e_s / f["m_s"] + 1.0,
                      (e_q + e_prod) / f["e_cell"] + 1.0, logp[c]], axis=-1)  # fmt: skip
    at = lambda a: _wall_faces(a, ax, ay)  # noqa: E731
    s_abs = jnp.abs(f["tau_n"])  # S by what balances it at the root (no second phi trace)
    work = jnp.abs(at(f["vs"])) * s_abs
    e_sw = at(f["bulk"].viscosity) * _outward_spread(f["vs"], ax, ay)
    e_qw = at(f["bulk"].conductivity) * _outward_spread(f["th"], ax, ay)
    scale = _energy_scale(f, at(f["vs"]), s_abs, f["d"], ax, ay)
    wall_rows = jnp.stack([jnp.abs(at(f["vg"])), e_sw + s_abs,
                           (e_qw + work + f["d"]) / scale + 1.0, at(logp)], axis=-1)  # fmt: skip
    r = jnp.zeros(f["vg"].shape + (4,), x.dtype)
    x3 = x.reshape(r.shape)
    for where, row in _symmetry_rows(x3, ax, ay, True) + _corner_rows(x3, True):
        r = r.at[where].set(row)
    r = r.at[1:-1, 1:-1].set(cell)
    r = _set_faces(r, wall_rows, ax, ay)
    vol = ax.h * ay.h / area
    al, vs, vg = f["al"][c], f["vs"][c], f["vg"][c]
    border = [vol * jnp.sum(jnp.abs(al * vs)) / jnp.abs(targets[0]) + 1.0]
    if n_border == 2:
        border.append(vol * jnp.sum(ug.rho * (1.0 - al) * jnp.abs(vg)) / targets[1] + 1.0)
    return _ROUNDING * eps * r.reshape(x.shape), _ROUNDING * eps * jnp.stack(border)


# ----------------------------------------------------------------------------------------------
# The scene


def _axes(flow: DuctFlow, grid, section):
    a = flow.half_width_x
    ax = _Axis.make(grid[0], 1.0, section != "quarter")
    ay = _Axis.make(grid[1], flow.half_width_y / a, section == "full")
    return ax, ay


def _initial(mat, ug, ws, wg, dpdz, mode, ax, ay, dtype):
    """The homogeneous flow (the riser's) with a parabolic `v_s` and gas wall layers of the
    drag length, on the nodes."""
    a0, vs0, dv0, theta0, delta, z0, p = _homogeneous(mat, ug, ws, wg, dpdz, mode)
    b = ay.lo + ay.n * ay.h  # y wall at b (units a)
    xn, yn = ax.nodes(dtype), ay.nodes(dtype)
    X, Y = jnp.meshgrid(xn, yn / b, indexing="ij")
    vs = vs0 * (1.0 + 0.15 * (2.0 - 3.0 * X**2 - 3.0 * Y**2))
    dx = jnp.clip(delta, 2.0 * ax.h, 0.2)
    dy = jnp.clip(delta, 2.0 * ay.h, 0.2 * b)
    vg = (vs + dv0) * jnp.tanh((1.0 - jnp.abs(X)) / dx) * jnp.tanh(b * (1.0 - jnp.abs(Y)) / dy)
    x = jnp.stack([vg, vs, jnp.full_like(vs, jnp.log(theta0)), jnp.full_like(vs, z0)], axis=-1)
    return x.reshape(-1, 4).astype(dtype), p.astype(dtype)


LINEAR_SOLVERS = ("auto", "direct", "krylov")
"""The linear solvers of a Newton step `solve_duct(linear_solver=...)` takes: `"direct"`
(the block-tridiagonal factorisation of two grid lines per block), `"krylov"` (GMRES with
a line preconditioner, :mod:`jaxbc._src.solvers.krylov`) or `"auto"`, the faster for the
grid (:data:`KRYLOV_FROM` cells and more: Krylov).

Value: `('auto', 'direct', 'krylov')`."""

KRYLOV_FROM = 16 * 16
"""`linear_solver="auto"` takes the Krylov solver from this many cells of the solved part
(measured: docs/duct.md)."""


def _krylov(solver: str, cells: int) -> bool:
    return solver == "krylov" or (solver == "auto" and cells >= KRYLOV_FROM)


def _coarse_grid(grid: tuple[int, int]) -> tuple[int, int]:
    """The grid a failed default start is retried from (:meth:`_Duct.retry`): `grid` halved
    at most three times (a refinement of at most 8, as the riser's grid sequence) while both
    sides stay even and the shorter one keeps at least 8 cells; `grid` itself if none."""
    nx, ny = grid
    k = 1
    while k < 8 and min(nx, ny) // (2 * k) >= 8 and nx % (4 * k) == 0 and ny % (4 * k) == 0:
        k *= 2
    return nx // k, ny // k


def _check_grid(n_cells) -> tuple[int, int]:
    if isinstance(n_cells, int | np.integer) and not isinstance(n_cells, bool):
        n_cells = (n_cells, n_cells)
    ok = (
        isinstance(n_cells, tuple)
        and len(n_cells) == 2
        and all(
            isinstance(n, int | np.integer) and not isinstance(n, bool) and n >= 4 and n % 2 == 0
            for n in n_cells
        )
    )
    if not ok:
        raise ValueError(
            f"n_cells must be an even integer >= 4 or a pair of them (n_x, n_y); got {n_cells!r}."
        )
    return int(n_cells[0]), int(n_cells[1])


class _Duct(Problem):
    """The duct for the driver: inputs `(flow, gas, material, wall_x, wall_y, section,
    start)`, `section` a static string in a pytree without leaves, `start` a solution on
    the same grid or `None`; the static grid `(n_x, n_y)`. With `dp/dz` given the default
    start is the solution at the gas flux of :func:`~jaxbc._src.solvers.riser.
    _probe_gas_flux` (:meth:`prepare`), as the riser's."""

    name = "duct"
    title = "duct"
    solution = DuctSolution
    error = DuctConvergenceError
    grid_fields = ("x", "y")
    # XLA's defaults: with the fusion emitters off a 16 x 16 quarter's Newton loop (the
    # scan of 144 x 144 block LUs) ran 3x slower in CPU time and compiled no faster
    compile_options: dict = {}

    def __init__(self, inputs, n_cells):
        super().__init__(inputs, n_cells)
        self.flow, self.gas, self.material, self.wall_x, self.wall_y, sec, self.start = inputs
        self.section, self.solver = sec.section, sec.solver
        self.ax, self.ay = _axes(self.flow, n_cells, self.section)
        a = self.flow.half_width_x
        self.mat, self.ug, self.U, self.stress = _scales(a, self.flow.gravity, self.gas,
                                                         self.material)  # fmt: skip
        self.area = (self.ax.n * self.ax.h) * (self.ay.n * self.ay.h)
        self.ws = self.flow.solids_flux / (self.material.rho_p * self.U)
        if self.flow.mode == "fluxes":
            self.wg = self.flow.gas_flux / (self.material.rho_p * self.U)
            self.targets, self.dpdz, self.n_border = jnp.stack([self.ws, self.wg]), None, 2
        else:
            self.wg, self.targets, self.n_border = None, self.ws[None], 1
            self.dpdz = self.flow.pressure_gradient / (self.material.rho_p * self.flow.gravity)

    @property
    def walls(self):
        return (self.wall_x, self.wall_y)

    @classmethod
    def check(cls, inputs, n_cells, tol, max_iter):
        flow, gas, material, wall_x, wall_y, sec, start = inputs
        _check_grid(n_cells)
        check_choice("section", sec.section, SECTIONS)
        walls = (1 if sec.section == "quarter" else 2, 2 if sec.section == "full" else 1)
        if start is not None and (
            not isinstance(start, DuctSolution)
            or (start.x_wall_slip.shape[-2], start.y_wall_slip.shape[-2]) != walls
        ):
            raise ValueError(
                f"initial must be a DuctSolution of a {sec.section} section (any grid) or None."
            )
        check_choice("linear_solver", sec.solver, LINEAR_SOLVERS)
        for name, value, kind in [("flow", flow, DuctFlow), ("gas", gas, Gas),
                                  ("material", material, Material), ("wall_x", wall_x, Wall),
                                  ("wall_y", wall_y, Wall)]:  # fmt: skip
            if not isinstance(value, kind):
                raise ValueError(f"{name} must be a {kind.__name__}; got {value!r}.")
        if (flow.pressure_gradient is None) == (flow.gas_flux is None):
            raise ValueError(
                "DuctFlow: give exactly one of pressure_gradient (dp/dz given) and gas_flux "
                "(both mass fluxes given, dp/dz solved for)."
            )
        sizes = [("half_width_x", flow.half_width_x), ("half_width_y", flow.half_width_y)]
        specs = _specs(flow, gas, material, sizes)
        ok = check_specs(specs + control_specs(tol, max_iter))
        return ok & check_wall("wall_x", wall_x) & check_wall("wall_y", wall_y)

    @classmethod
    def dtype(cls, inputs):
        return jnp.result_type(*jax.tree_util.tree_leaves(inputs[:5]), float)

    @classmethod
    def prepare(cls, inputs, n_cells, max_iter):
        flow, gas, material, wall_x, wall_y, sec, start = inputs
        full = (sec.section != "quarter", sec.section == "full")
        quarter = tuple(n // 2 if f else n for n, f in zip(n_cells, full, strict=True))
        if start is None and any(full) and all(n >= 4 and n % 2 == 0 for n in quarter):
            # a half or full section starts from the quarter's flow mirrored (the walls are
            # symmetric): from the homogeneous guess the full 16 x 16 section with
            # Wall(phi=0.1) on x and Wall(mu=0.3) on y stalled (residual 0.53 after 60 steps)
            frozen = jax.lax.stop_gradient((flow, gas, material, wall_x, wall_y))
            q = cls.prepare((*frozen, _Section("quarter", sec.solver), None), quarter,
                            max_iter)  # fmt: skip
            q = solve(cls, q, n_cells=quarter, max_iter=max_iter, throw=False)
            return flow, gas, material, wall_x, wall_y, sec, _mirrored(q, *full)
        if start is None and flow.mode == "pressure":
            # from the homogeneous guess Newton may find no flow with dp/dz given (as the
            # riser's mode (a)): start from the flow at a gas flux that carries the solids
            frozen = jax.lax.stop_gradient((flow, gas, material, wall_x, wall_y))
            probe = DuctFlow(frozen[0].half_width_x, frozen[0].half_width_y,
                             frozen[0].solids_flux, None, _probe_gas_flux(*frozen[:3]),
                             frozen[0].gravity)  # fmt: skip
            start = solve(cls, (probe, *frozen[1:], sec, None), n_cells=n_cells,
                          max_iter=max_iter, throw=False)  # fmt: skip
        return flow, gas, material, wall_x, wall_y, sec, start

    @classmethod
    def retry(cls, inputs, n_cells, max_iter):
        # a failed default start is retried from a coarse grid's solution (grid
        # sequencing): from the homogeneous guess, Theta ~ 130 U^2 against ~ 0.03 U^2 at the
        # root, Wall(mu=0, e_w=0.9, method="exact") on every face stalled on 16^2 cells and
        # converged on 8^2, and 16^2 and 32^2 from the 8^2 solution in 6 steps
        flow, gas, material, wall_x, wall_y, sec, start = inputs
        coarse = _coarse_grid(n_cells)
        if start is not None or coarse == tuple(n_cells):
            return None
        frozen = jax.lax.stop_gradient((flow, gas, material, wall_x, wall_y))
        q = solve(cls, (*frozen, sec, None), n_cells=coarse, max_iter=max_iter, throw=False)
        return flow, gas, material, wall_x, wall_y, sec, q

    def initial(self):
        dtype = jnp.result_type(self.ws)
        x0 = _initial(self.mat, self.ug, self.ws, self.wg, self.dpdz, self.flow.mode,
                      self.ax, self.ay, dtype)  # fmt: skip
        if self.start is None:
            return x0
        x1 = _from_solution(self, self.start)
        # a failed (NaN) start falls back on the default guess
        finite = jnp.all(jnp.isfinite(x1[0])) & jnp.all(jnp.isfinite(x1[1]))
        return jax.tree_util.tree_map(lambda a, b: jnp.where(finite, a, b), x1, x0)

    def residual(self, xp):
        return self.residual_with_aux(xp)[0]

    def residual_with_aux(self, xp):
        return _residual(xp, self.mat, self.ug, self.walls, self.targets, self.dpdz,
                         self.n_border, self.ax, self.ay, self.area)  # fmt: skip

    def noise(self, xp, f):
        return _noise(xp, f, self.ug, self.targets, self.n_border, self.ax, self.ay, self.area)

    def linear_solver(self):
        nx, ny = self.ax.n + 2, self.ay.n + 2
        transient = np.zeros((nx, ny, 4))
        transient[1:-1, 1:-1, :3] = 1.0
        args = ((nx * ny, 4), self.n_border, 2 * ny, transient.reshape(-1, 4),
                jnp.result_type(self.ws))  # fmt: skip
        if _krylov(self.solver, self.ax.n * self.ay.n):
            return krylov.GridKrylovSolver(*args, grid=(nx, ny))
        return banded.BorderedNewtonSolver(*args, grid=(nx, ny))

    def step_size(self, dxp):
        return _step_size(dxp)

    def outputs(self, xp):
        return _dimensional(self, xp)


def _mirrored(q: DuctSolution, full_x: bool, full_y: bool) -> DuctSolution:
    """A quarter's solution mirrored onto a half (`full_x`) or the full section."""

    def cells(v, axis, full):
        return jnp.concatenate([jnp.flip(v, axis), v], axis) if full else v

    out = {}
    for field in dataclasses.fields(q):
        v, name = getattr(q, field.name), field.name
        if name == "x" or name == "y":
            full = full_x if name == "x" else full_y
            v = jnp.concatenate([-jnp.flip(v), v]) if full else v
        elif name.startswith("x_wall_"):
            v = cells(jnp.concatenate([v, v]) if full_x else v, 1, full_y)
        elif name.startswith("y_wall_"):
            v = cells(jnp.concatenate([v, v]) if full_y else v, 1, full_x)
        elif jnp.ndim(v) == 2:
            v = cells(cells(v, 0, full_x), 1, full_y)
        out[name] = v
    return DuctSolution(**out)


def _nodes(a, cell, wx, wy, ax: _Axis, ay: _Axis):
    """The node array `a` `(n_x + 2, n_y + 2)` with its cells and wall faces set (`wx`
    `(walls, n_y)`, `wy` `(walls, n_x)`, low wall first)."""
    a = a.at[1:-1, 1:-1].set(cell)
    for k, side in enumerate(ax.walls):
        a = a.at[side, 1:-1].set(wx[k])
    for k, side in enumerate(ay.walls):
        a = a.at[1:-1, side].set(wy[k])
    return a


def _from_solution(p: _Duct, sol: DuctSolution):
    """The unknowns of a solution of the same section, on the same or a coarser grid: its
    cells and wall faces, symmetry faces and corners by their own rows, then (another grid)
    interpolated linearly along `x` and `y` in the unknowns' variables between the nodes."""
    U, mat = p.U, p.material
    # the solution's own grid: its nodes first
    ax, ay = _axes(p.flow, (sol.x.shape[-1], sol.y.shape[-1]), p.section)
    nx, ny = ax.n + 2, ay.n + 2
    walls_x, walls_y = len(ax.walls), len(ay.walls)

    nodes = lambda cell, wx, wy: _nodes(jnp.zeros((nx, ny), cell.dtype), cell, wx, wy, ax, ay)  # noqa: E731

    def own_rows(x, ax, ay):  # each row solved for its own node (coefficient 1)
        for rows in (lambda v: _symmetry_rows(v, ax, ay), _corner_rows):
            for where, row in rows(x):
                x = x.at[where].add(-row)
        return x

    dtype = sol.gas_velocity.dtype
    zero_x, zero_y = jnp.zeros((walls_x, ay.n), dtype), jnp.zeros((walls_y, ax.n), dtype)
    logit = lambda al: jnp.log(al / (mat.alpha_max - al))  # noqa: E731
    x = jnp.stack([
        nodes(sol.gas_velocity / U, zero_x, zero_y),
        nodes(sol.solids_velocity / U, sol.x_wall_slip / U, sol.y_wall_slip / U),
        nodes(jnp.log(sol.theta / U**2), jnp.log(sol.x_wall_theta / U**2),
              jnp.log(sol.y_wall_theta / U**2)),
        nodes(logit(sol.alpha), logit(sol.x_wall_alpha), logit(sol.y_wall_alpha)),
    ], axis=-1)  # fmt: skip
    x = own_rows(x, ax, ay)
    if (ax.n, ay.n) != (p.ax.n, p.ay.n):
        along = lambda new, old: jax.vmap(  # noqa: E731
            lambda col: jnp.interp(new, old, col), in_axes=1, out_axes=1
        )
        for axis, (fine, coarse) in enumerate([(p.ax, ax), (p.ay, ay)]):
            new, old = fine.nodes(dtype), coarse.nodes(dtype)
            x = jnp.moveaxis(x, axis, 0)
            x = jax.vmap(along(new, old), in_axes=2, out_axes=2)(x)
            x = jnp.moveaxis(x, 0, axis)
        x = own_rows(x, p.ax, p.ay)
    logp = jnp.log(sol.solids_pressure / p.stress)
    dpdz = sol.pressure_gradient / (mat.rho_p * p.flow.gravity)
    border = jnp.stack([logp, dpdz]) if p.flow.mode == "fluxes" else logp[None]
    return x.reshape(-1, 4), border


def _dimensional(p: _Duct, xp):
    x, border = xp
    ax, ay = p.ax, p.ay
    f = _fields(x, p.mat, p.ug, ax, ay)
    c = f["cells"]
    U, stress, a = p.U, p.stress, p.flow.half_width_x
    s, _, dvs = _walls_at(f, p.mat, p.walls, ax, ay)
    at = lambda v: _wall_faces(v, ax, ay)  # noqa: E731
    phi, _ = wall_specularities(p.walls, at(f["vs"]), at(f["th"]), -dvs, p.mat,
                                _face_walls(ax, ay))  # fmt: skip
    tau_g = -at(f["mu_g"]) * _outward_gradients(f["vg"], ax, ay)
    kx = len(ax.walls) * ay.n

    def split(v, scale):  # (x walls (walls, n_y), y walls (walls, n_x))
        return (v[:kx] * scale).reshape(len(ax.walls), ay.n), (v[kx:] * scale).reshape(
            len(ay.walls), ax.n
        )

    if p.flow.mode == "fluxes":
        dpdz = border[1] * p.material.rho_p * p.flow.gravity
    else:
        dpdz = jnp.asarray(p.flow.pressure_gradient, x.dtype)
    ws, wg = _fluxes_mean(f, p.ug, ax, ay, p.area)
    out = dict(x=ax.centres(x.dtype) * a, y=ay.centres(x.dtype) * a,
               gas_velocity=f["vg"][c] * U, solids_velocity=f["vs"][c] * U,
               theta=f["th"][c] * U**2, alpha=f["al"][c],
               solids_flux_profile=p.material.rho_p * f["al"][c] * f["vs"][c] * U)  # fmt: skip
    faces = [("slip", at(f["vs"]), U), ("theta", at(f["th"]), U**2),
             ("alpha", at(f["al"]), 1.0), ("phi", phi, 1.0), ("solids_stress", s, stress),
             ("gas_stress", tau_g, stress)]  # fmt: skip
    for name, v, scale in faces:
        out[f"x_wall_{name}"], out[f"y_wall_{name}"] = split(v, scale)
    mass = p.material.rho_p * U
    return dict(out, pressure_gradient=dpdz, solids_pressure=jnp.exp(border[0]) * stress,
                gas_flux=wg * mass, solids_flux=ws * mass)  # fmt: skip


@pytree(meta=("section", "solver"))
class _Section:
    """The solved part of the section and the linear solver as a static input (no leaves)."""

    section: str = "quarter"
    solver: str = "auto"


def solve_duct(
    flow: DuctFlow,
    gas: Gas,
    material: Material,
    wall_x: Wall,
    wall_y: Wall | None = None,
    *,
    n_cells: int | tuple[int, int] = 16,
    section: str = "quarter",
    tol: float | None = None,
    max_iter: int = 60,
    throw: bool = True,
    initial: DuctSolution | None = None,
    linear_solver: str = "auto",
) -> DuctSolution:
    r"""Solve steady fully developed gas–solid upflow in a rectangular duct.

    Model, boundary conditions and discretisation: see :mod:`jaxbc._src.solvers.duct`.
    Differentiable with respect to every array field of `flow`, `gas`, `material` and the
    walls (implicit derivatives of the converged discrete equations); `jit`/`vmap`-able.

    Parameters
    ----------
    flow : DuctFlow
        Half-widths `a`, `b`, solids flux and exactly one of `pressure_gradient` or
        `gas_flux`.
    gas : Gas
        As for the riser.
    material : Material
        As for the riser (`d_p <= min(a, b)/10`).
    wall_x : Wall
        The Johnson–Jackson wall at `x = +-a` (constant `phi` or from collision physics);
        each face its own `phi`.
    wall_y : Wall, optional
        The wall at `y = +-b`; default `wall_x`.
    n_cells : int or (int, int)
        Cells `(n_x, n_y)` of the solved part (each even, `>= 4`; static).
    section : {"quarter", "half", "full"}
        The solved part: a quarter (symmetry at `x = 0`, `y = 0`), a half (`y = 0`) or the
        full section; the same flow (static).
    tol : float, optional
        Newton tolerance relative to each row's rounding-error bound (default `1e-12` in
        float64, `1e-4` in float32).
    max_iter : int
        Newton iteration limit.
    throw : bool
        Raise :class:`DuctConvergenceError` when the solve fails (eagerly, or from the
        compiled program under `jit`/`vmap`/`grad`).
    initial : DuctSolution, optional
        Start Newton from this solution of the same section, on the same grid or another
        (interpolated; continuation). Default: the homogeneous flow; with `dp/dz` given, the
        solution at a gas flux of five terminal velocities (or the homogeneous flow's)
        first, as the riser's. A default start that fails in an eager call is retried once
        from the solution on a coarser grid (halved while the shorter side keeps 8 cells, a
        refinement of at most 8); under `jit`/`vmap` it is not.
    linear_solver : {"auto", "direct", "krylov"}
        The linear solve of each Newton step and of the implicit derivatives (static):
        the direct block-tridiagonal factorisation, `O(n_x n_y^3)`; matrix-free GMRES
        preconditioned by the grid lines, `O(n_x n_y)` a Krylov iteration; or `"auto"`,
        direct below :data:`KRYLOV_FROM` cells of the solved part and Krylov from there
        (the measured crossover, docs/duct.md). The same solution to the tolerance.

    Returns
    -------
    DuctSolution
        Fields on the grid, the wall faces' values, `dp/dz`, fluxes, the Newton outcome.

    Raises
    ------
    ValueError
        For concrete out-of-range inputs (naming the field and its range), both or neither of
        `pressure_gradient` and `gas_flux`, a bad `n_cells` or `section`.
    DuctConvergenceError
        With `throw=True` when the solve fails.
    """
    wall_y = wall_x if wall_y is None else wall_y
    grid = _check_grid(n_cells)
    return solve(_Duct, (flow, gas, material, wall_x, wall_y, _Section(section, linear_solver),
                 initial),
                 n_cells=grid, tol=tol, max_iter=max_iter, throw=throw)  # fmt: skip


def duct_budgets(solution: DuctSolution, flow: DuctFlow, gas: Gas, material: Material,
                 wall_x: Wall, wall_y: Wall | None = None) -> dict:  # fmt: skip
    r"""Axial momentum and granular energy balances of the solved part, per metre of duct (SI).

    From the returned fields and wall-face values (the solver's own face fluxes):
    `pressure_force = A (-dp/dz)`, `weight = sum V (eps rho_g + alpha rho_p) g`,
    `wall_shear = sum_f L_f (tau_g,f + S_f)` along the solved walls' perimeter,
    `momentum_imbalance = pressure_force - weight - wall_shear` (N/m); `shear_production =
    sum V mu_s |grad v_s|^2` (the solver's telescoping face sum), `wall_slip_work = sum L_f
    v_f S_f`, `wall_dissipation = sum L_f D_f`, `wall_flux = wall_slip_work -
    wall_dissipation` (net, into the flow: Eq. 28), `collisional_dissipation`,
    `drag_dissipation` and `energy_imbalance = shear_production + wall_flux -
    collisional_dissipation - drag_dissipation` (W/m). Both imbalances vanish to the solver
    tolerance.

    Parameters
    ----------
    solution : DuctSolution
        One converged solve with the same inputs.
    flow, gas, material, wall_x, wall_y
        As for :func:`solve_duct`.

    Returns
    -------
    dict of str to jax.Array
        Scalars.

    Raises
    ------
    ValueError
        From the closures and wall terms for concrete out-of-range inputs.
    """
    wall_y = wall_x if wall_y is None else wall_y
    x, y = solution.x, solution.y
    hx, hy = x[1] - x[0], y[1] - y[0]
    vol = hx * hy
    area = vol * x.shape[-1] * y.shape[-1]
    g, rho_p = flow.gravity, material.rho_p
    eps = 1.0 - solution.alpha
    pressure_force = area * -solution.pressure_gradient
    weight = vol * jnp.sum(eps * gas.rho + solution.alpha * rho_p) * g
    wall_shear = hy * jnp.sum(solution.x_wall_gas_stress + solution.x_wall_solids_stress) + (
        hx * jnp.sum(solution.y_wall_gas_stress + solution.y_wall_solids_stress)
    )
    d_x = wall_dissipations((wall_x,), solution.x_wall_theta[..., None],
                            solution.x_wall_alpha[..., None], material)[..., 0]  # fmt: skip
    d_y = wall_dissipations((wall_y,), solution.y_wall_theta[..., None],
                            solution.y_wall_alpha[..., None], material)[..., 0]  # fmt: skip
    work = hy * jnp.sum(solution.x_wall_slip * solution.x_wall_solids_stress) + hx * jnp.sum(
        solution.y_wall_slip * solution.y_wall_solids_stress
    )
    floor = 1e-12 * jnp.sqrt(g * flow.half_width_x)  # the solver's
    dv = solution.gas_velocity - solution.solids_velocity
    beta = drag_coefficient(solution.alpha, dv, gas, material, slip_floor=floor)
    gamma = vol * jnp.sum(dissipation_rate(solution.alpha, solution.theta, material))
    damp = vol * jnp.sum(3.0 * beta * solution.theta) if gas.damping else 0.0 * gamma
    prod = vol * jnp.sum(_shear_production(solution, material))
    wall_d = hy * jnp.sum(d_x) + hx * jnp.sum(d_y)
    return dict(
        pressure_force=pressure_force,
        weight=weight,
        wall_shear=wall_shear,
        momentum_imbalance=pressure_force - weight - wall_shear,
        shear_production=prod,
        wall_flux=work - wall_d,
        wall_slip_work=work,
        wall_dissipation=wall_d,
        collisional_dissipation=gamma,
        drag_dissipation=damp,
        energy_imbalance=prod + work - wall_d - gamma - damp,
    )


def _shear_production(solution: DuctSolution, material: Material):
    """The solver's shear production per unit volume in the cells (SI), from the returned
    cells and wall faces (symmetry and corner nodes, which no flux reads, the next cell's)."""
    x, y = solution.x, solution.y
    lo_x, lo_y = solution.x_wall_slip.shape[-2] == 2, solution.y_wall_slip.shape[-2] == 2
    ax = _Axis(x.shape[-1], x[1] - x[0], x[0] - 0.5 * (x[1] - x[0]), lo_x)
    ay = _Axis(y.shape[-1], y[1] - y[0], y[0] - 0.5 * (y[1] - y[0]), lo_y)

    def nodes(cell, wx, wy):
        return _nodes(jnp.pad(cell, 1, mode="edge"), cell, wx, wy, ax, ay)

    al = nodes(solution.alpha, solution.x_wall_alpha, solution.y_wall_alpha)
    th = nodes(solution.theta, solution.x_wall_theta, solution.y_wall_theta)
    vs = nodes(solution.solids_velocity, solution.x_wall_slip, solution.y_wall_slip)
    mu = lun_closures(al, th, material).viscosity
    return _production(_flux(mu, vs, 0, ax), _flux(mu, vs, 1, ay), vs, ax, ay)
