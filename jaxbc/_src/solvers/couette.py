r"""Steady granular plane Couette flow between Johnson–Jackson walls.

A differentiable solver that embeds the wall terms of :mod:`jaxbc.boundary`: the textbook case of
Johnson & Jackson (J. Fluid Mech. 176, 1987), granular material sheared between a stationary wall
(``y = 0``, "bottom") and a wall moving at ``U_w`` along ``x`` (``y = H``, "top"); no gas, no
gravity, fully developed. Unknowns across the gap: velocity ``u(y)``, granular temperature
``Theta(y)`` and volume fraction ``alpha(y)``; the mean volume fraction fixes the pressure.

Equations (steady, ``d/dx = 0``)::

    d tau / dy = 0,            tau = mu_s du/dy                 (x momentum)
    d P / dy = 0,              P = P(alpha, Theta)              (y momentum)
    d/dy(kappa dTheta/dy) + tau du/dy - gamma = 0               (fluctuation energy)
    (1/H) int alpha dy = alpha_mean

Closures (Lun, Savage, Jeffrey & Chepurniy, J. Fluid Mech. 140 (1984) 223–256, in the form MFiX
uses for ``KT_TYPE = LUN_1984``; ``eta = (1 + e)/2``, ``g0`` the radial distribution)::

    P       = rho_p alpha Theta (1 + 4 eta alpha g0)
    mu_s    = ((2 + a)/3) [ mu* / (eta (2 - eta) g0) (1 + 8/5 eta alpha g0)
                            (1 + 8/5 eta (3 eta - 2) alpha g0) + 3/5 eta mu_b ]
              mu* = (5/96) rho_p d_p sqrt(pi Theta),   mu_b = (256/(5 pi)) mu* alpha^2 g0
    kappa   = kappa* [ (1/g0 + 12/5 eta alpha)(1 + 12/5 eta^2 (4 eta - 3) alpha g0)
                       + 64/(25 pi) (41 - 33 eta) (eta alpha)^2 g0 ]
              kappa* = 75 rho_p d_p sqrt(pi Theta) / (48 eta (41 - 33 eta))
    gamma   = 12 (1 - e^2) rho_p alpha^2 g0 Theta^(3/2) / (sqrt(pi) d_p)

``a`` is MFiX's constant ``ALPHA = 1.6`` (:attr:`Material.lun_alpha`; ``1`` recovers the original
theory). ``g0`` is Bagnold's ``1/(1 - (alpha/alpha_max)^(1/3))`` as in Eq. 27 (default) or
Carnahan–Starling ``(1 - alpha/2)/(1 - alpha)^3``; the same ``g0`` enters the wall terms.

Walls (Eq. 28–31): the particle shear stress balances the collisional wall stress ``S`` (Eq. 30),
``tau(0) = S(u(0))`` and ``tau(H) = -S(u(H) - U_w)``; the conductive flux of fluctuation energy
into the flow is ``u_sl S - D`` (Eq. 28, 29). ``phi`` per wall from any jaxbc method
(:class:`Wall`). The spin correction (Eq. 45–46) uses the normal gradient of the slip velocity
into the flow.

Discretisation: finite volume on ``N`` uniform cells (``N`` even), cell-centred unknowns plus the
wall-face states. Interior fluxes take arithmetic means of the cell properties; wall fluxes use
the wall-face properties and the second-order one-sided gradient ``(9 f_0 - f_1 - 8 f_w)/(3h)``.
Shear heating in a cell is ``sum over its faces of tau_f (u_f - u_i)`` (``u_f`` the face velocity):
the cell values telescope to ``tau (u(H) - u(0))``, so the discrete energy balance

    tau U_w = h sum gamma_i + D(0) + D(H)        (wall work = bulk + wall dissipation)

holds to the solver tolerance. The system is solved by Newton's method with a backtracking line
search in ``(u, log Theta, logit(alpha/alpha_max), log P)``; the Jacobian is block tridiagonal
(pairs of cells) bordered by the pressure, assembled from 16 coloured JVPs and solved in
``O(N)``. Derivatives of the solution with respect to every parameter come from the implicit
function theorem (:func:`jax.lax.custom_root`), never from the iterations.

Initial guess: uniform ``alpha = alpha_mean`` and uniform ``Theta`` (the homogeneous simple-shear
balance ``mu_s (U_w/H)^2 = gamma``), linear ``u`` without slip. From it Newton converged (to
``1e-12``, in 4–20 iterations) over, one parameter at a time about ``alpha_mean = 0.3``,
``H/d_p = 20``, ``e = e_w = 0.9``, ``mu_w = 0.3`` (Bagnold, ``alpha_max = 0.65``, 32 cells, methods
"fit", "exact" with spin, constant): ``0.02 <= alpha_mean <= 0.6``, ``5 <= H/d_p <= 100``,
``0.5 <= e <= 1``, ``0.5 <= e_w <= 1``, ``0.05 <= mu_w <= 1`` (to 2 with "exact"; "fit" is
Eq. 44's range ``k < 10``), constant ``0.05 <= phi <= 0.8``. Beyond, the core approaches random
close packing (``alpha -> alpha_max``, ``Theta -> 0``: a plug that needs frictional stresses,
not modelled) or ``phi -> 0`` removes the shear; non-convergence is then reported.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxbc._src.boundary import collisional_wall_stress, wall_dissipation
from jaxbc._src.domain import check_choice, check_range, is_concrete

__all__ = [
    "CouetteConvergenceError",
    "CouetteFlow",
    "CouetteSolution",
    "Material",
    "Wall",
    "conductivity",
    "dissipation_rate",
    "energy_budget",
    "radial_distribution",
    "shear_viscosity",
    "solids_pressure",
    "solve_couette",
]

RADIAL = ("bagnold", "carnahan_starling")
WALL_METHODS = ("constant", "auto", "exact", "fit", "series", "quadrature", "surrogate")
_SQRT_PI = math.sqrt(math.pi)


def _pytree(data, meta=()):
    """Frozen dataclass registered with JAX: ``data`` fields are leaves, ``meta`` static."""

    def wrap(cls):
        cls = dataclasses.dataclass(frozen=True)(cls)
        jax.tree_util.register_dataclass(cls, data_fields=list(data), meta_fields=list(meta))
        return cls

    return wrap


@_pytree(data=("e", "d_p", "rho_p", "alpha_max", "lun_alpha"), meta=("radial",))
class Material:
    """Particle properties for the bulk closures.

    Parameters
    ----------
    e : float
        Particle–particle restitution coefficient, ``0 < e <= 1``.
    d_p : float
        Particle diameter, m.
    rho_p : float
        Particle density, kg/m^3.
    alpha_max : float
        Packing limit of the Bagnold radial distribution (Eq. 27), ``0 < alpha_max < 1``.
    lun_alpha : float
        MFiX's factor ``(2 + a)/3`` constant ``a`` in the shear viscosity (1.6 as in MFiX).
    radial : {"bagnold", "carnahan_starling"}
        Radial distribution ``g0`` (static).
    """

    e: Any = 0.9
    d_p: Any = 1e-3
    rho_p: Any = 2500.0
    alpha_max: Any = 0.65
    lun_alpha: Any = 1.6
    radial: str = "bagnold"

    def __post_init__(self):
        check_choice("radial", self.radial, RADIAL)


@_pytree(data=("mu", "e_w", "phi"), meta=("method", "spin", "law"))
class Wall:
    """One Johnson–Jackson wall: ``phi`` from collision physics or a constant (Eq. 28–31, 41–46).

    Parameters
    ----------
    mu : float
        Particle–wall friction coefficient ``mu_w >= 0`` (unused with ``method="constant"``).
    e_w : float
        Particle–wall restitution ``0 <= e_w <= 1``: wall dissipation (Eq. 29) and ``k``.
    phi : float, optional
        Constant specularity coefficient, required with ``method="constant"`` (as MFiX and
        OpenFOAM take it by default).
    method : str
        ``"constant"`` or a method of :func:`jaxbc.effective_specularity` (``"auto"``,
        ``"exact"``, ``"fit"`` (Eq. 43/44), ``"series"`` (Eq. 42), ...). Static.
    spin : bool
        Apply the spin correction Eq. 45–46 (static).
    law : str
        Collision law ``"rigid"`` or ``"wu"`` (static).
    """

    mu: Any = 0.3
    e_w: Any = 0.9
    phi: Any = None
    method: str = "auto"
    spin: bool = False
    law: str = "rigid"

    def __post_init__(self):
        check_choice("method", self.method, WALL_METHODS)


@_pytree(data=("wall_speed", "gap", "alpha_mean"))
class CouetteFlow:
    """Flow parameters: top-wall speed ``U_w > 0`` (m/s), gap ``H`` (m), mean volume fraction."""

    wall_speed: Any = 1.0
    gap: Any = 0.02
    alpha_mean: Any = 0.3


@_pytree(
    data=(
        "y",
        "u",
        "theta",
        "alpha",
        "u_wall",
        "theta_wall",
        "alpha_wall",
        "slip",
        "wall_shear_stress",
        "pressure",
        "converged",
        "iterations",
        "residual",
    )
)
class CouetteSolution:
    """Converged Couette profiles (SI units).

    ``y, u, theta, alpha``: cell centres and cell values, shape ``(N,)``. ``u_wall``,
    ``theta_wall``, ``alpha_wall``, ``slip``: wall-face values ``[bottom, top]``; ``slip`` is
    ``u - U_wall`` (``[u(0), u(H) - U_w]``). ``wall_shear_stress``: ``S`` on each wall
    (Eq. 30), ``[S(u(0)), -S(u(H) - U_w)]``, equal to the uniform shear stress ``tau``.
    ``pressure``: uniform solids pressure. ``converged``, ``iterations`` and ``residual``
    (max scaled residual) report the Newton solve.
    """

    y: jax.Array
    u: jax.Array
    theta: jax.Array
    alpha: jax.Array
    u_wall: jax.Array
    theta_wall: jax.Array
    alpha_wall: jax.Array
    slip: jax.Array
    wall_shear_stress: jax.Array
    pressure: jax.Array
    converged: jax.Array
    iterations: jax.Array
    residual: jax.Array


class CouetteConvergenceError(RuntimeError):
    """Raised in eager mode when the Newton solve does not converge."""


# ----------------------------------------------------------------------------------------------
# Closures (Lun et al. 1984, MFiX LUN_1984)


def radial_distribution(alpha, material: Material):
    """Radial distribution ``g0``: Bagnold (Eq. 27's factor) or Carnahan–Starling."""
    alpha = jnp.asarray(alpha)
    if material.radial == "bagnold":
        return 1.0 / (1.0 - jnp.cbrt(alpha / material.alpha_max))
    return (1.0 - 0.5 * alpha) / (1.0 - alpha) ** 3


def solids_pressure(alpha, theta, material: Material):
    """Solids pressure ``P = rho_p alpha Theta (1 + 4 eta alpha g0)`` (Lun et al. 1984)."""
    eta = 0.5 * (1.0 + material.e)
    g0 = radial_distribution(alpha, material)
    return material.rho_p * alpha * theta * (1.0 + 4.0 * eta * alpha * g0)


def shear_viscosity(alpha, theta, material: Material):
    """Shear viscosity ``mu_s`` of Lun et al. (1984) with MFiX's ``(2 + a)/3`` factor."""
    eta = 0.5 * (1.0 + material.e)
    g0 = radial_distribution(alpha, material)
    mu_star = (5.0 / 96.0) * material.rho_p * material.d_p * jnp.sqrt(math.pi * theta)
    mu_b = 256.0 / (5.0 * math.pi) * mu_star * alpha**2 * g0
    ag = alpha * g0
    kinetic = (
        mu_star
        / (eta * (2.0 - eta) * g0)
        * (1.0 + 1.6 * eta * ag)
        * (1.0 + 1.6 * eta * (3.0 * eta - 2.0) * ag)
    )
    return (2.0 + material.lun_alpha) / 3.0 * (kinetic + 0.6 * eta * mu_b)


def conductivity(alpha, theta, material: Material):
    """Conductivity of granular temperature ``kappa`` (Lun et al. 1984, MFiX form)."""
    eta = 0.5 * (1.0 + material.e)
    g0 = radial_distribution(alpha, material)
    k_star = (
        75.0
        * material.rho_p
        * material.d_p
        * jnp.sqrt(math.pi * theta)
        / (48.0 * eta * (41.0 - 33.0 * eta))
    )
    bracket = (1.0 / g0 + 2.4 * eta * alpha) * (
        1.0 + 2.4 * eta**2 * (4.0 * eta - 3.0) * alpha * g0
    ) + 64.0 / (25.0 * math.pi) * (41.0 - 33.0 * eta) * (eta * alpha) ** 2 * g0
    return k_star * bracket


def dissipation_rate(alpha, theta, material: Material):
    """Collisional dissipation ``gamma = 12 (1-e^2) rho_p alpha^2 g0 Theta^1.5/(sqrt(pi) d_p)``."""
    g0 = radial_distribution(alpha, material)
    return (
        12.0
        * (1.0 - material.e**2)
        * material.rho_p
        * alpha**2
        * g0
        * theta**1.5
        / (_SQRT_PI * material.d_p)
    )


# ----------------------------------------------------------------------------------------------
# Discretisation, in units of H, U_w and rho_p (the problem is scale-free in U_w).


def _unit_material(material: Material, flow: CouetteFlow) -> Material:
    return dataclasses.replace(material, rho_p=1.0, d_p=material.d_p / flow.gap)


def _wall_stress(wall: Wall, u_slip, theta, alpha, dudn, mat: Material):
    """``S`` (Eq. 30) for one wall, ``dudn`` the slip gradient into the flow (spin only)."""
    g0 = radial_distribution(alpha, mat)
    common = dict(rho_p=mat.rho_p, alpha_max=mat.alpha_max, g0=g0)
    if wall.method == "constant":
        return collisional_wall_stress(u_slip, theta, alpha, phi=wall.phi, **common)
    spin = dict(d_p=mat.d_p, dudn=dudn) if wall.spin else {}
    return collisional_wall_stress(
        u_slip,
        theta,
        alpha,
        mu=wall.mu,
        e_w=wall.e_w,
        law=wall.law,
        method=wall.method,
        **spin,
        **common,
    )


def _wall_dissipation(wall: Wall, theta, alpha, mat: Material):
    g0 = radial_distribution(alpha, mat)
    return wall_dissipation(
        theta, alpha, rho_p=mat.rho_p, alpha_max=mat.alpha_max, e_w=wall.e_w, g0=g0
    )


def _state(x, mat: Material):
    """Physical ``(u, Theta, alpha)`` rows from unknowns ``(u, log Theta, logit(alpha/amax))``."""
    return x[:, 0], jnp.exp(x[:, 1]), mat.alpha_max * jax.nn.sigmoid(x[:, 2])


def _fluxes(x, mat: Material, wall_speed=1.0):
    """Face shear stresses ``tau``, conductive fluxes ``q`` (+y) and wall gradients, ``N+1`` faces.

    ``x`` has ``N + 2`` rows: bottom wall face, ``N`` cells, top wall face.
    """
    n = x.shape[0] - 2
    h = 1.0 / n
    u, th, al = _state(x, mat)
    mu = shear_viscosity(al, th, mat)
    ka = conductivity(al, th, mat)

    def wall_grad(f, w, c0, c1):  # second order, wall face at distance 0, cells at h/2, 3h/2
        return (9.0 * f[c0] - f[c1] - 8.0 * f[w]) / (3.0 * h)

    du_b, dt_b = wall_grad(u, 0, 1, 2), wall_grad(th, 0, 1, 2)
    du_t, dt_t = -wall_grad(u, -1, -2, -3), -wall_grad(th, -1, -2, -3)  # d/dy at the top
    cells = slice(1, n + 1)
    mu_c, ka_c, u_c, th_c = mu[cells], ka[cells], u[cells], th[cells]
    mu_f = 0.5 * (mu_c[1:] + mu_c[:-1])
    ka_f = 0.5 * (ka_c[1:] + ka_c[:-1])
    tau_in = mu_f * (u_c[1:] - u_c[:-1]) / h
    q_in = -ka_f * (th_c[1:] - th_c[:-1]) / h
    tau = jnp.concatenate([(mu[0] * du_b)[None], tau_in, (mu[-1] * du_t)[None]])
    q = jnp.concatenate([(-ka[0] * dt_b)[None], q_in, (-ka[-1] * dt_t)[None]])
    u_face = jnp.concatenate([u[:1], 0.5 * (u_c[1:] + u_c[:-1]), u[-1:]])
    return tau, q, u_face, (du_b, du_t)


def _residual(xp, mat: Material, bottom: Wall, top: Wall, alpha_mean, scale=None):
    """Scaled residuals, same structure as the unknowns ``(x, log P)``.

    Row 0 / ``N+1`` (walls): slip (Eq. 31), energy flux (Eq. 28), pressure. Cell rows:
    x momentum, fluctuation energy, pressure. Scalar: mean volume fraction.
    """
    x, logp = xp
    n = x.shape[0] - 2
    h = 1.0 / n
    u, th, al = _state(x, mat)
    tau, q, u_face, (du_b, du_t) = _fluxes(x, mat)
    cells = slice(1, n + 1)
    u_c, th_c, al_c = u[cells], th[cells], al[cells]

    mom = tau[1:] - tau[:-1]
    heating = tau[1:] * (u_face[1:] - u_c) + tau[:-1] * (u_c - u_face[:-1])
    energy = -(q[1:] - q[:-1]) + heating - h * dissipation_rate(al_c, th_c, mat)
    log_p = jnp.log(solids_pressure(al, th, mat)) - logp

    # Walls: S along the slip; the wall exerts -S. The top slip gradient into the flow is -du/dy.
    s_b = _wall_stress(bottom, u[0], th[0], al[0], du_b, mat)
    s_t = _wall_stress(top, u[-1] - 1.0, th[-1], al[-1], -du_t, mat)
    d_b = _wall_dissipation(bottom, th[0], al[0], mat)
    d_t = _wall_dissipation(top, th[-1], al[-1], mat)
    slip_b = tau[0] - s_b
    slip_t = tau[-1] + s_t
    flux_b = q[0] - (u[0] * s_b - d_b)  # flux into the flow at y = 0 is +q
    flux_t = -q[-1] - ((u[-1] - 1.0) * s_t - d_t)  # and -q at y = H

    if scale is None:
        # Flux rows relative to the current viscous stress scale: with a fixed scale the
        # collapsed state Theta -> 0 (where every flux vanishes) would attract the line search.
        scale = jax.lax.stop_gradient(jnp.mean(shear_viscosity(al_c, th_c, mat)))
    wall_b = jnp.stack([slip_b, flux_b, log_p[0] * scale])
    wall_t = jnp.stack([slip_t, flux_t, log_p[-1] * scale])
    cell = jnp.stack([mom, energy, log_p[cells] * scale], axis=1)
    r = jnp.concatenate([wall_b[None], cell, wall_t[None]]) / scale
    mean = h * jnp.sum(al_c) / alpha_mean - 1.0
    return r, mean


# ----------------------------------------------------------------------------------------------
# Block-tridiagonal bordered linear algebra. Unknown rows ("triples") couple to rows at most two
# away (the wall gradients); pairing triples gives 6x6 blocks that couple only to neighbours.

_SIGMA0 = 0.0  # start as plain Newton; pseudo-time only after a failed line search
_SIGMA_MIN = 1e-3
_COLOURS = 5  # triples j and j + 5 never meet in one equation


def _band_index(rows: int):
    """Static gather indices for the pair blocks ``[K, shift, a, b]`` (see :func:`_jacobian`).

    Pair ``K`` holds triples ``2K + a``; its block against pair ``K + shift`` holds
    ``d r[2K + a] / d x[2(K + shift) + b]``, read from the colour of column triple ``j``.
    """
    m = rows // 2
    k, s, a, b = np.meshgrid(np.arange(m), np.arange(-1, 2), [0, 1], [0, 1], indexing="ij")
    row = 2 * k + a
    col = 2 * (k + s) + b
    ok = (col >= 0) & (col < rows) & (np.abs(col - row) <= 2)
    return row, np.mod(col, _COLOURS), ok


def _jacobian(lin, vjp_mean, shape, dtype):
    """Blocks of the Jacobian of a linear map ``lin(dx, dp) -> (dr, dmean)``.

    Column triples ``j`` and ``j + 5`` never meet in one equation, so 15 coloured JVPs (plus
    one for the pressure column) give every band entry; the dense mean-volume-fraction row
    comes from one VJP. Returns ``(lower, diag, upper)`` of shape ``(M, 6, 6)`` (pairs of
    triples), the pressure column ``b`` and the mean row ``c``, both ``(M, 6)``.
    """
    rows = shape[0]
    m = rows // 2
    seeds = np.zeros((_COLOURS, 3, rows, 3))
    for colour in range(_COLOURS):
        for comp in range(3):
            seeds[colour, comp, np.arange(rows) % _COLOURS == colour, comp] = 1.0
    seeds = np.concatenate([seeds.reshape(-1, rows, 3), np.zeros((1, rows, 3))])
    p_seeds = np.zeros(seeds.shape[0])
    p_seeds[-1] = 1.0
    jv, _ = jax.vmap(lin)(jnp.asarray(seeds, dtype), jnp.asarray(p_seeds, dtype))
    b = jv[-1]
    # [row triple, colour, row comp, column comp]
    jvt = jnp.transpose(jv[:-1].reshape(_COLOURS, 3, rows, 3), (2, 0, 3, 1))
    row, colour, ok = _band_index(rows)
    blocks = jnp.where(ok[..., None, None], jvt[row, colour], 0.0)  # [K, s, a, b, r, c]
    blocks = jnp.transpose(blocks, (0, 1, 2, 4, 3, 5)).reshape(m, 3, 6, 6)
    c = vjp_mean()
    return blocks[:, 0], blocks[:, 1], blocks[:, 2], b.reshape(m, 6), c.reshape(m, 6)


def _block_factor(lower, diag, upper):
    """Block-Thomas factorisation (pivoted LU of each eliminated diagonal block)."""

    def forward(c_prev, blocks):
        lo, di, up = blocks
        lu = jax.scipy.linalg.lu_factor(di - lo @ c_prev)
        c_new = jax.scipy.linalg.lu_solve(lu, up)
        return c_new, (lu, c_new)

    _, (lus, cs) = jax.lax.scan(forward, jnp.zeros((6, 6), diag.dtype), (lower, diag, upper))
    return lower, lus, cs


def _block_substitute(factors, rhs):
    """Solve with :func:`_block_factor` output; linear in ``rhs`` ``(M, 6)`` (transposable)."""
    lower, lus, cs = factors

    def forward(r_prev, blocks):
        lo, lu, r = blocks
        r_new = jax.scipy.linalg.lu_solve(lu, r - lo @ r_prev)
        return r_new, r_new

    _, rs = jax.lax.scan(forward, jnp.zeros(6, rhs.dtype), (lower, lus, rhs))

    def backward(x_next, blocks):
        c, r = blocks
        x = r - c @ x_next
        return x, x

    _, xs = jax.lax.scan(backward, jnp.zeros(6, rhs.dtype), (cs, rs), reverse=True)
    return xs


def _bordered_solve(jac, r, mean):
    """Solve ``[A b; c 0] [dx; dp] = [r; mean]`` by the Schur complement of ``A``."""
    lower, diag, upper, b, c = jac
    m = diag.shape[0]
    factors = _block_factor(lower, diag, upper)
    y = _block_substitute(factors, r.reshape(m, 6))
    z = _block_substitute(factors, b)
    dp = (jnp.sum(c * y) - mean) / jnp.sum(c * z)
    return (y - z * dp).reshape(r.shape), dp


def _assemble(fun_lin, rows, dtype):
    """Jacobian blocks of the linear map ``fun_lin`` on ``(x, log P)``."""
    shape = (rows, 3)

    def vjp_mean():
        _, pull = jax.vjp(fun_lin, (jnp.zeros(shape, dtype), jnp.zeros((), dtype)))
        ((cx, _),) = pull((jnp.zeros(shape, dtype), jnp.ones((), dtype)))
        return cx

    return _jacobian(lambda dx, dp: fun_lin((dx, dp)), vjp_mean, shape, dtype)


def _linear_solve(fun_lin, rows, dtype, rhs):
    """Solve ``fun_lin(dx) = rhs`` for the linear map ``fun_lin`` on ``(x, log P)``."""
    return _bordered_solve(_assemble(fun_lin, rows, dtype), rhs[0], rhs[1])


def _pseudo_time(jac, sigma):
    """Subtract ``sigma |J_ii|`` on the diagonal of the cell momentum and energy rows.

    Pseudo-transient continuation: ``(J - sigma D) dx = -F`` is a backward-Euler step of
    ``dx/dt = F`` (diffusion makes these diagonals negative); ``sigma -> 0`` is Newton.
    """
    lower, diag, upper, b, c = jac
    m = diag.shape[0]
    mask = np.zeros((2 * m, 3))
    mask[1:-1, :2] = 1.0  # cells: momentum, energy
    d = jnp.abs(jnp.diagonal(diag, axis1=1, axis2=2)) * mask.reshape(m, 6)
    diag = diag - jnp.eye(6, dtype=diag.dtype) * (sigma * d)[:, None, :]
    return lower, diag, upper, b, c


def _sqnorm(r):
    return jnp.sum(r[0] ** 2) + r[1] ** 2


def _maxnorm(r):
    return jnp.maximum(jnp.max(jnp.abs(r[0])), jnp.abs(r[1]))


def _newton(fun, x0, tol, max_iter, max_step=2.0, sigma0=None):
    """Newton's method, globalised by a backtracking line search and pseudo-time damping.

    The direction solves ``(J - sigma D) dx = -F`` (:func:`_pseudo_time`); the step is capped
    at ``max_step`` in the log variables and halved until ``|F|^2`` decreases (Armijo). If 12
    halvings do not do, the step is rejected and ``sigma`` raised tenfold; after an accepted
    step ``sigma`` follows the residual (switched evolution relaxation), so the iteration ends
    as Newton, quadratically.
    """
    rows = x0[0].shape[0]
    dtype = x0[0].dtype

    def step(state):
        x, it, _, sigma = state
        fx, lin = jax.linearize(fun, x)
        jac = _pseudo_time(_assemble(lin, rows, dtype), sigma)
        dx, dp = _bordered_solve(jac, -fx[0], -fx[1])
        big = jnp.maximum(jnp.max(jnp.abs(dx[:, 1:])), jnp.abs(dp))
        lam0 = jnp.minimum(1.0, max_step / jnp.where(big > 0, big, 1.0))
        f0 = _sqnorm(fx)

        def ls_cond(s):
            lam, _, _, m, k = s
            return (m > (1.0 - 1e-4 * lam) * f0) & (k < 12)

        def ls_body(s):  # the first pass tries lam0
            lam = 0.5 * s[0]
            xn = (x[0] + lam * dx, x[1] + lam * dp)
            fn = fun(xn)
            m = _sqnorm(fn)
            return lam, xn, _maxnorm(fn), jnp.where(jnp.isfinite(m), m, jnp.inf), s[4] + 1

        inf = jnp.asarray(jnp.inf, dtype)
        lam, xn, resn, m, _ = jax.lax.while_loop(ls_cond, ls_body, (2.0 * lam0, x, inf, inf, 0))
        ok = m <= (1.0 - 1e-4 * lam) * f0
        ratio = jnp.sqrt(m / f0)
        sigma_n = jnp.where(ok, sigma * jnp.clip(ratio, 0.01, 1.0), 10.0 * sigma + _SIGMA_MIN)
        x = jax.tree_util.tree_map(lambda a, b: jnp.where(ok, a, b), xn, x)
        res = jnp.where(ok, resn, _maxnorm(fx))
        return x, it + 1, res, sigma_n

    def cond(state):
        return (state[2] > tol) & (state[1] < max_iter)

    sigma0 = _SIGMA0 if sigma0 is None else sigma0
    init = (x0, jnp.asarray(0), jnp.asarray(jnp.inf, dtype), jnp.asarray(sigma0, dtype))
    x, it, res, _ = jax.lax.while_loop(cond, step, init)
    return x, (it.astype(dtype), res)  # float aux: custom_root gives aux zero tangents


def _initial_guess(n, mat: Material, alpha_mean):
    """Uniform ``alpha = alpha_mean`` and ``Theta`` (homogeneous simple shear), linear ``u``."""
    one = jnp.ones((), jnp.result_type(alpha_mean, float))
    mu1 = shear_viscosity(alpha_mean, one, mat)  # ~ sqrt(Theta)
    gam1 = dissipation_rate(alpha_mean, one, mat)  # ~ Theta^1.5
    theta0 = jnp.clip(mu1 / jnp.maximum(gam1, 1e-30 * mu1), 1e-6, 0.05)
    z0 = jnp.log(alpha_mean / (mat.alpha_max - alpha_mean))
    row = jnp.stack([0.5 * one, jnp.log(theta0), z0])
    x = jnp.broadcast_to(row, (n + 2, 3))
    # simple shear without slip: a uniform u would start both walls at full slip
    y = jnp.concatenate([jnp.zeros(1), (jnp.arange(n) + 0.5) / n, jnp.ones(1)]).astype(one.dtype)
    x = x.at[:, 0].set(y)
    logp = jnp.log(solids_pressure(alpha_mean, theta0, mat))
    return (x, logp), mu1 * jnp.sqrt(theta0)


def _solve_unit(flow, material, bottom, top, n, tol, max_iter):
    mat = _unit_material(material, flow)
    x0, _ = _initial_guess(n, mat, flow.alpha_mean)

    def fun(xp):
        return _residual(xp, mat, bottom, top, flow.alpha_mean)

    def tangent_solve(lin, y):
        return _linear_solve(lin, n + 2, x0[0].dtype, y)

    def solve(f, guess):
        return _newton(f, guess, tol, max_iter)

    xp = jax.lax.custom_root(fun, x0, solve, tangent_solve, has_aux=True)
    return xp, mat


def _dimensional(xp, aux, flow, material, bottom, top, tol):
    (x, logp), (it, res) = xp, aux
    n = x.shape[0] - 2
    mat = _unit_material(material, flow)
    u, th, al = _state(x, mat)
    tau, _, _, (du_b, du_t) = _fluxes(x, mat)
    s_b = _wall_stress(bottom, u[0], th[0], al[0], du_b, mat)
    s_t = _wall_stress(top, u[-1] - 1.0, th[-1], al[-1], -du_t, mat)
    U, H = flow.wall_speed, flow.gap
    stress = material.rho_p * U**2
    converged = res <= tol
    bad = lambda a: jnp.where(converged, a, jnp.nan)  # never a quiet wrong answer
    h = 1.0 / n
    y = (jnp.arange(n, dtype=u.dtype) + 0.5) * h * H
    return CouetteSolution(
        y=y,
        u=bad(u[1:-1] * U),
        theta=bad(th[1:-1] * U**2),
        alpha=bad(al[1:-1]),
        u_wall=bad(jnp.stack([u[0], u[-1]]) * U),
        theta_wall=bad(jnp.stack([th[0], th[-1]]) * U**2),
        alpha_wall=bad(jnp.stack([al[0], al[-1]])),
        slip=bad(jnp.stack([u[0], u[-1] - 1.0]) * U),
        wall_shear_stress=bad(jnp.stack([s_b, -s_t]) * stress),
        pressure=bad(jnp.exp(logp) * stress),
        converged=converged,
        iterations=it.astype(jnp.int32),
        residual=res,
    )


def _check_inputs(flow, material, bottom, top, n_cells):
    if not isinstance(n_cells, int | np.integer) or n_cells < 4 or n_cells % 2:
        raise ValueError(f"n_cells must be an even integer >= 4; got {n_cells!r}.")
    check_range("wall_speed", flow.wall_speed, 0.0, lo_open=True)
    check_range("gap", flow.gap, 0.0, lo_open=True)
    check_range("e", material.e, 0.0, 1.0, lo_open=True)
    check_range("d_p", material.d_p, 0.0, lo_open=True)
    check_range("rho_p", material.rho_p, 0.0, lo_open=True)
    check_range("alpha_max", material.alpha_max, 0.0, 1.0, lo_open=True, hi_open=True)
    check_range("lun_alpha", material.lun_alpha, 0.0)
    if is_concrete(flow.gap) and is_concrete(material.d_p):
        check_range("d_p / gap", np.asarray(material.d_p) / np.asarray(flow.gap), 0.0, 0.5)
    if is_concrete(material.alpha_max):
        hi = float(np.max(material.alpha_max))
        check_range("alpha_mean", flow.alpha_mean, 0.0, hi, lo_open=True, hi_open=True)
    for name, wall in (("bottom", bottom), ("top", top)):
        check_range(f"{name}.mu", wall.mu, 0.0)
        check_range(f"{name}.e_w", wall.e_w, 0.0, 1.0)
        if (wall.method == "constant") != (wall.phi is not None):
            raise ValueError(f"{name}.phi is required with method='constant' and only then.")
        if wall.phi is not None:
            check_range(f"{name}.phi", wall.phi, 0.0, 1.0)


def _default_tol(dtype) -> float:
    return 1e-12 if jnp.finfo(dtype).bits >= 64 else 1e-4


def solve_couette(
    flow: CouetteFlow,
    material: Material,
    bottom: Wall,
    top: Wall | None = None,
    *,
    n_cells: int = 64,
    tol: float | None = None,
    max_iter: int = 60,
) -> CouetteSolution:
    r"""Solve steady plane Couette flow between Johnson–Jackson walls (Eq. 27–31).

    The bottom wall (``y = 0``) is at rest, the top wall (``y = H``) moves at ``U_w``. Both carry
    the slip condition (Eq. 31 with the collisional stress Eq. 30) and the energy condition
    (Eq. 28 with the dissipation Eq. 29), ``phi`` per wall as :class:`Wall` says (constant, or
    Eq. 41–44 from collision physics, with or without the spin correction Eq. 45–46). Bulk
    closures of Lun et al. (1984), see the module docstring.

    Differentiable with respect to every array field of ``flow``, ``material`` and the walls
    (``mu_w``, ``e_w``, ``phi``, ``e``, ``d_p``, ``U_w``, ``alpha_mean``, ...) by implicit
    differentiation of the converged discrete equations; jit- and vmap-able.

    Parameters
    ----------
    flow : CouetteFlow
        Wall speed ``U_w > 0``, gap ``H > 0``, mean volume fraction ``0 < alpha_mean <
        alpha_max``.
    material : Material
        Particle restitution, diameter (``d_p <= H/2``), density, packing limit, ``g0`` choice.
    bottom, top : Wall
        Wall models; ``top`` defaults to ``bottom``.
    n_cells : int
        Number of uniform cells, even, ``>= 4`` (static).
    tol : float, optional
        Newton tolerance on the max-norm of the scaled residual; default ``1e-12`` in float64,
        ``1e-4`` in float32 (may be traced).
    max_iter : int
        Newton iteration limit (may be traced).

    Returns
    -------
    CouetteSolution
        Profiles and wall values in SI units. Under ``jit`` or ``vmap`` a solve that did not
        converge has ``converged = False`` and NaN fields.

    Raises
    ------
    ValueError
        For concrete out-of-range parameters (naming the parameter and its range).
    CouetteConvergenceError
        In eager mode, when Newton's method does not reach ``tol`` in ``max_iter`` iterations.
    """
    top = bottom if top is None else top
    _check_inputs(flow, material, bottom, top, n_cells)
    dtype = jnp.result_type(*jax.tree_util.tree_leaves((flow, material, bottom, top)), float)
    if tol is None:
        tol = _default_tol(dtype)
    sol = _solve_jit(flow, material, bottom, top, int(n_cells), tol, max_iter)
    if is_concrete(sol.converged) and not bool(np.all(np.asarray(sol.converged))):
        raise CouetteConvergenceError(
            f"Couette solve did not converge in {int(np.max(sol.iterations))} Newton iterations "
            f"(max scaled residual {np.max(np.asarray(sol.residual)):.3e} > tol {tol:g})."
        )
    return sol


def _solve_impl(flow, material, bottom, top, n, tol, max_iter):
    dtype = jnp.result_type(*jax.tree_util.tree_leaves((flow, material, bottom, top)), float)
    cast = lambda t: jax.tree_util.tree_map(lambda a: jnp.asarray(a, dtype), t)
    flow, material, bottom, top = map(cast, (flow, material, bottom, top))
    tol, max_iter = jnp.asarray(tol, dtype), jnp.asarray(max_iter, jnp.int32)
    (xp, aux), _ = _solve_unit(flow, material, bottom, top, n, tol, max_iter)
    return _dimensional(xp, aux, flow, material, bottom, top, tol)


_solve_jit = jax.jit(_solve_impl, static_argnums=(4,))


def energy_budget(
    solution: CouetteSolution,
    flow: CouetteFlow,
    material: Material,
    bottom: Wall,
    top: Wall | None = None,
) -> dict:
    r"""Global fluctuation-energy budget per unit wall area (W/m^2).

    Returns ``wall_work = U_w S_top`` (work of the moving wall), ``bulk_dissipation`` (midpoint
    sum of ``gamma`` over the cells, as discretised), ``wall_dissipation`` ``[D(0), D(H)]``
    (Eq. 29) and ``imbalance = wall_work - bulk - sum(wall)``, zero to solver tolerance.
    """
    top = bottom if top is None else top
    h = flow.gap / solution.y.shape[-1]
    bulk = h * jnp.sum(dissipation_rate(solution.alpha, solution.theta, material), axis=-1)
    walls = jnp.stack(
        [
            _wall_dissipation(w, solution.theta_wall[..., i], solution.alpha_wall[..., i], material)
            for i, w in enumerate((bottom, top))
        ],
        axis=-1,
    )
    work = flow.wall_speed * solution.wall_shear_stress[..., 1]
    return dict(
        wall_work=work,
        bulk_dissipation=bulk,
        wall_dissipation=walls,
        imbalance=work - bulk - jnp.sum(walls, axis=-1),
    )
