r"""Steady granular plane Couette flow between Johnson–Jackson walls.

A differentiable solver that embeds the wall terms of :mod:`jaxbc.boundary`: the textbook case of
Johnson & Jackson (J. Fluid Mech. 176, 1987), granular material sheared between a stationary wall
(`y = 0`, "bottom") and a wall moving at `U_w` along `x` (`y = H`, "top"); no gas, no
gravity, fully developed. Unknowns across the gap: velocity `u(y)`, granular temperature
`Theta(y)` and volume fraction `alpha(y)`; the mean volume fraction fixes the pressure.

Equations (steady, `d/dx = 0`)::

    d tau / dy = 0,            tau = mu_s du/dy                 (x momentum)
    d P / dy = 0,              P = P(alpha, Theta)              (y momentum)
    d/dy(kappa dTheta/dy) + tau du/dy - gamma = 0               (fluctuation energy)
    (1/H) int alpha dy = alpha_mean

Closures: Lun et al. (1984) as MFiX's `LUN_1984` (:mod:`jaxbc._src.solvers.closures`, shared by
every solver); the same `g0` enters the wall terms.

Walls (Eq. 28–31): the particle shear stress balances the collisional wall stress `S` (Eq. 30),
`tau(0) = S(u(0))` and `tau(H) = -S(u(H) - U_w)`; the conductive flux of fluctuation energy
into the flow is `u_sl S - D` (Eq. 28, 29). `phi` per wall: a constant, or from any jaxbc
method (:class:`Wall`). The spin correction (Eq. 45–46) uses the normal gradient of the slip
velocity into the flow.

Discretisation: finite volume on `N` uniform cells (`N` even), cell-centred unknowns plus the
wall-face states. Interior fluxes take arithmetic means of the cell properties; wall fluxes use
the wall-face properties and the second-order one-sided gradient `(9 f_0 - f_1 - 8 f_w)/(3h)`.
Shear heating in a cell is `sum over its faces of tau_f (u_f - u_i)` (`u_f` the face velocity):
the cell values telescope to `tau (u(H) - u(0))`, so the discrete energy balance

    tau U_w = h sum gamma_i + D(0) + D(H)        (wall work = bulk + wall dissipation)

holds to the solver tolerance. Unknowns `(u, log Theta, logit(alpha/alpha_max))` on `N + 2`
nodes plus `log P`. The layers below are generic: the Jacobian is banded (bandwidth 2 nodes,
the wall gradients) and bordered by the pressure, assembled from 16 coloured JVPs and solved in
`O(N)` (:mod:`jaxbc._src.solvers.banded`); Newton's method with a backtracking line search and a
pseudo-time fallback on the cell momentum and energy rows, and implicit derivatives with respect
to every parameter, never through the iterations (:mod:`jaxbc._src.solvers.newton`); the wall
terms of both walls in one call (:mod:`jaxbc._src.solvers.walls`); the solve, its
linearisation and its tangents as separate programs (:mod:`jaxbc._src.solvers.compile`).

Initial guess: uniform `alpha = alpha_mean` and uniform `Theta` (the homogeneous simple-shear
balance `mu_s (U_w/H)^2 = gamma`), linear `u` without slip. From it Newton converged (to
`1e-12`, in 4–20 iterations) over, one parameter at a time about `alpha_mean = 0.3`,
`H/d_p = 20`, `e = e_w = 0.9`, `mu_w = 0.3` (Bagnold, `alpha_max = 0.65`, 32 cells, methods
"fit", "exact" with spin, constant): `0.02 <= alpha_mean <= 0.6`, `5 <= H/d_p <= 100`,
`0.5 <= e <= 1`, `0.5 <= e_w <= 1`, `0.05 <= mu_w <= 1` (to 2 with "exact"; "fit" is
Eq. 44's range `k < 10`), constant `0.05 <= phi <= 0.8`. Beyond, the core approaches random
close packing (`alpha -> alpha_max`, `Theta -> 0`: a plug that needs frictional stresses,
not modelled) or `phi -> 0` removes the shear; non-convergence is then reported. When the
guess fails, the solve continues along :func:`_path` from a reference flow inside that range
(the driver's `Problem.path`, in the compiled program): `gap = 2 d_p`, `alpha_mean = 1e-3`
and `e = 1e-3` converge so.

Bad input: every field is checked before anything is compiled (`ValueError` naming it); traced,
a non-finite or out-of-range entry starts Newton at NaN, so the result is `nonfinite` with
NaN profiles (:func:`~jaxbc._src.solvers.walls.check_specs`).

Failures: the Newton solve ends with a :class:`~jaxbc._src.solvers.results.RESULTS` code,
stored in :attr:`CouetteSolution.result`. With `throw=True` (the default)
:func:`solve_couette` raises :class:`CouetteConvergenceError` (a
:class:`~jaxbc._src.solvers.results.ConvergenceError`) naming it: eagerly, and under
`jit`/`vmap`/`grad` from a runtime check inside the compiled program (JAX reports it as a
`JaxRuntimeError` carrying the message). With `throw=False` a failed solve returns
`converged = False`, its `result` code and NaN profiles, never a quiet wrong answer.

The scene is a :class:`~jaxbc._src.solvers.driver.Problem` (`_Couette`): the driver
(:func:`~jaxbc._src.solvers.driver.solve`) checks and casts the inputs, compiles and runs
the solve and raises; this module holds the physics.
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxbc._src.pytree import pytree
from jaxbc._src.solvers import banded
from jaxbc._src.solvers.closures import Material, dissipation_rate, lun_closures
from jaxbc._src.solvers.driver import ConvergenceError, Problem, Solution, solve
from jaxbc._src.solvers.walls import (
    Spec,
    Wall,
    check_arguments,
    check_specs,
    check_wall,
    checked_pair,
    control_specs,
    material_specs,
    ratio,
    wall_dissipations,
    wall_terms,
)

__all__ = [
    "CouetteConvergenceError",
    "CouetteFlow",
    "CouetteSolution",
    "Wall",
    "energy_budget",
    "solve_couette",
]


@pytree
class CouetteFlow:
    """Flow parameters: top-wall speed `U_w > 0` (m/s), gap `H` (m), mean volume fraction.

    A frozen dataclass registered as a JAX pytree; every field is a leaf (traced,
    differentiable, vmappable).

    Parameters
    ----------
    wall_speed : float or array_like
        Speed `U_w > 0` of the top wall (`y = H`) along `x`, m/s; the bottom wall is at
        rest.
    gap : float or array_like
        Wall spacing `H > 0`, m, at least two particle diameters (`d_p / H <= 1/2`).
    alpha_mean : float or array_like
        Mean solids volume fraction over the gap, `0 < alpha_mean < alpha_max`; it fixes the
        (uniform) solids pressure.

    Raises
    ------
    ValueError
        Never on construction (nothing is checked here): :func:`solve_couette` raises it for
        concrete fields out of range (naming the field and its range).
    """

    wall_speed: Any = 1.0
    gap: Any = 0.02
    alpha_mean: Any = 0.3


@pytree
class CouetteSolution(Solution):
    """Converged Couette profiles (SI units).

    `y, u, theta, alpha`: cell centres and cell values, shape `(N,)`. `u_wall`,
    `theta_wall`, `alpha_wall`, `slip`: wall-face values `[bottom, top]`; `slip` is
    `u - U_wall` (`[u(0), u(H) - U_w]`). `wall_shear_stress`: `S` on each wall
    (Eq. 30), `[S(u(0)), -S(u(H) - U_w)]`, equal to the uniform shear stress `tau`.
    `pressure`: uniform solids pressure. `converged`, `iterations` and `residual`
    (max scaled residual) report the Newton solve; `result` is its
    :class:`~jaxbc._src.solvers.newton.RESULTS` code (`int32`, 0 when converged). When not
    converged every profile and wall value is NaN.

    Built by :func:`solve_couette` (a frozen dataclass registered as a JAX pytree, every field
    a leaf); the fields are its constructor's parameters, the last four (the Newton outcome,
    from :class:`~jaxbc._src.solvers.driver.Solution`) keyword-only. The shapes below are
    those of one solve: a solve under `vmap` adds the batch axes in front. Floating fields have the
    floating dtype of the inputs (`float64` only with `jax_enable_x64`).

    Parameters
    ----------
    y : jax.Array
        Cell centres `(i + 1/2) H / N`, m, shape `(N,)` (finite even when not converged).
    u : jax.Array
        Particle velocity along `x` in the cells, m/s, shape `(N,)`.
    theta : jax.Array
        Granular temperature in the cells, m^2/s^2, shape `(N,)`.
    alpha : jax.Array
        Solids volume fraction in the cells, shape `(N,)`, `0 < alpha < alpha_max`.
    u_wall : jax.Array
        Particle velocity at the wall faces `[u(0), u(H)]`, m/s, shape `(2,)`.
    theta_wall : jax.Array
        Granular temperature at the wall faces, m^2/s^2, shape `(2,)`.
    alpha_wall : jax.Array
        Solids volume fraction at the wall faces, shape `(2,)`.
    slip : jax.Array
        Slip velocities `[u(0), u(H) - U_w]`, m/s, shape `(2,)`.
    wall_shear_stress : jax.Array
        `[S(u(0)), -S(u(H) - U_w)]` (Eq. 30), Pa, shape `(2,)`; both equal `tau`.
    pressure : jax.Array
        Uniform solids pressure `P` (Lun et al. 1984), Pa, shape `()`.
    converged : jax.Array
        `bool`, shape `()`: `result == RESULTS.successful`.
    iterations : jax.Array
        `int32`, shape `()`: Newton steps taken, accepted and rejected.
    residual : jax.Array
        Max-norm of the scaled residual at the last accepted iterate, shape `()`.
    result : jax.Array
        `int32`, shape `()`: the :class:`~jaxbc._src.solvers.newton.RESULTS` code.

    Raises
    ------
    ValueError
        Never: the fields are not checked (the class only holds :func:`solve_couette`'s
        outcome, which raises :class:`CouetteConvergenceError` itself).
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


class CouetteConvergenceError(ConvergenceError):
    """Raised with `throw=True` when the Couette solve fails: a :class:`ConvergenceError`.

    Catch :class:`ConvergenceError` for any scene. Under `jit`/`vmap` JAX reports it as a
    `jax.errors.JaxRuntimeError` carrying its message (see
    :class:`~jaxbc._src.solvers.results.ConvergenceError`).

    Parameters
    ----------
    message : str
        The scene, the result code and its explanation.
    result : RESULTS
        Why (the first failing code of a batch).
    solution : CouetteSolution or None
        The flagged, NaN-filled solution (`None` when raised inside a compiled program).

    Attributes
    ----------
    result : RESULTS
        As given.
    solution : CouetteSolution or None
        As given.
    """


# ----------------------------------------------------------------------------------------------
# Discretisation, in units of H, U_w and rho_p (the problem is scale-free in U_w).


def _unit_material(material: Material, flow: CouetteFlow) -> Material:
    return dataclasses.replace(material, rho_p=1.0, d_p=material.d_p / flow.gap)


def _state(x, mat: Material):
    """Physical `(u, Theta, alpha)` rows from unknowns `(u, log Theta, logit(alpha/amax))`."""
    return x[:, 0], jnp.exp(x[:, 1]), mat.alpha_max * jax.nn.sigmoid(x[:, 2])


class _Discrete(NamedTuple):
    """The discrete state at the unknowns `x` (`N + 2` rows: bottom wall face, `N` cells, top
    wall face): `u`, `Theta`, `alpha` and the closures on every row, the `N + 1` face shear
    stresses `tau`, conductive fluxes `q` (+y) and face velocities, the wall gradients."""

    u: jax.Array
    th: jax.Array
    al: jax.Array
    bulk: Any  # closures.LunClosures on every row
    tau: jax.Array
    q: jax.Array
    u_face: jax.Array
    du_b: jax.Array
    du_t: jax.Array


def _discrete(x, mat: Material) -> _Discrete:
    """:class:`_Discrete` at `x`: the closures evaluated once, on every row."""
    n = x.shape[0] - 2
    h = 1.0 / n
    u, th, al = _state(x, mat)
    bulk = lun_closures(al, th, mat)
    mu, ka = bulk.viscosity, bulk.conductivity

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
    return _Discrete(u, th, al, bulk, tau, q, u_face, du_b, du_t)


_WALLS = np.array([0, -1])  # the wall rows of x


def _walls(d: _Discrete, mat: Material, bottom: Wall, top: Wall):
    """`(S, D)` at `[bottom, top]`: S along the slip (the wall exerts -S); the top slip
    gradient into the flow is `-du/dy`."""
    u, th, al = d.u[_WALLS], d.th[_WALLS], d.al[_WALLS]
    slip = u - jnp.array([0.0, 1.0], u.dtype)
    dudn = jnp.stack([d.du_b, -d.du_t])
    return wall_terms((bottom, top), slip, th, al, dudn, mat, contact=d.bulk.contact[_WALLS])


def _residual(xp, mat: Material, bottom: Wall, top: Wall, alpha_mean, scale=None):
    """Scaled residuals, same structure as the unknowns `(x, log P)`, and the
    :class:`_Discrete` state they come from (for :func:`_noise`).

    Row 0 / `N+1` (walls): slip (Eq. 31), energy flux (Eq. 28), pressure. Cell rows:
    x momentum, fluctuation energy, pressure. Scalar: mean volume fraction.
    """
    x, logp = xp
    n = x.shape[0] - 2
    h = 1.0 / n
    d = _discrete(x, mat)
    u, tau, q, u_face = d.u, d.tau, d.q, d.u_face
    cells = slice(1, n + 1)
    u_c, al_c = u[cells], d.al[cells]

    mom = tau[1:] - tau[:-1]
    heating = tau[1:] * (u_face[1:] - u_c) + tau[:-1] * (u_c - u_face[:-1])
    energy = -(q[1:] - q[:-1]) + heating - h * d.bulk.dissipation[cells]
    log_p = jnp.log(d.bulk.pressure) - logp

    (s_b, s_t), (d_b, d_t) = _walls(d, mat, bottom, top)
    slip_b = tau[0] - s_b
    slip_t = tau[-1] + s_t
    flux_b = q[0] - (u[0] * s_b - d_b)  # flux into the flow at y = 0 is +q
    flux_t = -q[-1] - ((u[-1] - 1.0) * s_t - d_t)  # and -q at y = H

    if scale is None:
        # Flux rows relative to the current viscous stress scale: with a fixed scale the
        # collapsed state Theta -> 0 (where every flux vanishes) would attract the line search.
        scale = jax.lax.stop_gradient(jnp.mean(d.bulk.viscosity[cells]))
    wall_b = jnp.stack([slip_b, flux_b, log_p[0] * scale])
    wall_t = jnp.stack([slip_t, flux_t, log_p[-1] * scale])
    cell = jnp.stack([mom, energy, log_p[cells] * scale], axis=1)
    r = jnp.concatenate([wall_b[None], cell, wall_t[None]]) / scale
    mean = h * jnp.sum(al_c) / alpha_mean - 1.0
    return (r, mean), d


_ROUNDING = 4.0  # safety factor on the first-order rounding-error bound of the residual


def _noise(xp, d: _Discrete):
    """A bound on the rounding error of each entry of :func:`_residual` (same structure), from
    the discrete state `d` the residual computed at `xp`.

    Machine epsilon times the magnitudes each entry cancels from: a face flux `c (f_{i+1} -
    f_i)/h` errs by `eps c (|f_{i+1}| + |f_i|)/h`, the shear heating `tau (u_f - u_i)` by
    `eps |tau| (|u_f| + |u_i|)`; relative to the rows this grows as `N` to `N^2`. Newton
    stops when every entry is within `tol` of its bound (`newton_solve(noise=...)`).
    """
    x, _ = xp
    n = x.shape[0] - 2
    h = 1.0 / n
    eps = jnp.finfo(x.dtype).eps
    tau, q, u_face = d.tau, d.q, d.u_face
    mu, ka = d.bulk.viscosity, d.bulk.conductivity
    cells = slice(1, n + 1)
    au, at = jnp.abs(d.u), d.th

    def spread(coef, a):  # rounding magnitude of coef df/dy on the N + 1 faces
        c, ac = coef[cells], a[cells]
        inner = 0.5 * (c[1:] + c[:-1]) * (ac[1:] + ac[:-1]) / h
        b = coef[0] * (9.0 * a[1] + a[2] + 8.0 * a[0]) / (3.0 * h)
        t = coef[-1] * (9.0 * a[-2] + a[-3] + 8.0 * a[-1]) / (3.0 * h)
        return jnp.concatenate([b[None], inner, t[None]])

    e_tau, e_q = spread(mu, au), spread(ka, at)
    ac = au[cells]
    e_heat = jnp.abs(tau[1:]) * (jnp.abs(u_face[1:]) + ac) + jnp.abs(tau[:-1]) * (
        ac + jnp.abs(u_face[:-1])
    )
    gamma = h * d.bulk.dissipation[cells]
    scale = jax.lax.stop_gradient(jnp.mean(mu[cells]))  # as _residual scales its rows
    # the wall terms S, D by what balances them at the root (|tau|, |q|): evaluating them
    # again would trace the specularity a second time into the Newton loop
    s_b, s_t, d_b, d_t = jnp.abs(tau[0]), jnp.abs(tau[-1]), jnp.abs(q[0]), jnp.abs(q[-1])
    # log P errs by eps g0 more near packing: alpha = alpha_max sigmoid(z) rounds `1 -
    # alpha/alpha_max` to eps absolute, and g0 ~ 3/(1 - alpha/alpha_max) (a core near packing
    # at small e stalled at a residual of 5e-12 on 64 cells, a bound of 9e-15)
    g0 = d.bulk.contact / jax.nn.sigmoid(x[:, 2])
    logp = (jnp.abs(jnp.log(d.bulk.pressure)) + 1.0 + g0) * scale
    mom = e_tau[1:] + e_tau[:-1] + jnp.abs(tau[1:]) + jnp.abs(tau[:-1])
    energy = e_q[1:] + e_q[:-1] + e_heat + jnp.abs(q[1:]) + jnp.abs(q[:-1]) + gamma
    wall_b = jnp.stack([e_tau[0] + s_b, e_q[0] + au[0] * s_b + d_b, logp[0]])
    wall_t = jnp.stack([e_tau[-1] + s_t, e_q[-1] + (au[-1] + 1.0) * s_t + d_t, logp[-1]])
    cell = jnp.stack([mom, energy, logp[cells]], axis=1)
    r = jnp.concatenate([wall_b[None], cell, wall_t[None]]) / scale
    return _ROUNDING * eps * r, _ROUNDING * eps * jnp.asarray(2.0, x.dtype)


# ----------------------------------------------------------------------------------------------
# Newton's method on the discrete equations, with the banded linear solver.

_BANDWIDTH = 2  # the one-sided wall gradients reach two nodes into the flow


def _linear_solver(rows: int, dtype) -> banded.BorderedNewtonSolver:
    """The Newton step's solver on the unknowns `(x, log P)`: banded `x`, the scalar
    pressure as a border; pseudo-time on the cell momentum and energy rows (diffusion makes
    their diagonals negative)."""
    transient = np.zeros((rows, 3))
    transient[1:-1, :2] = 1.0  # cells: momentum, energy
    return banded.BorderedNewtonSolver((rows, 3), 1, _BANDWIDTH, transient, dtype, True)


def _step_size(dxp):
    """Largest change of a log variable (`u` is O(1) and unbounded: not capped)."""
    dx, dp = dxp
    return jnp.maximum(jnp.max(jnp.abs(dx[:, 1:])), jnp.abs(dp))


def _initial_guess(n, mat: Material, alpha_mean):
    """Uniform `alpha = alpha_mean` and `Theta` (homogeneous simple shear), linear `u`."""
    one = jnp.ones((), jnp.result_type(alpha_mean, float))
    bulk1 = lun_closures(alpha_mean, one, mat)
    mu1, gam1 = bulk1.viscosity, bulk1.dissipation  # ~ sqrt(Theta), ~ Theta^1.5
    theta0 = jnp.clip(mu1 / jnp.maximum(gam1, 1e-30 * mu1), 1e-6, 0.05)
    z0 = jnp.log(alpha_mean / (mat.alpha_max - alpha_mean))
    row = jnp.stack([0.5 * one, jnp.log(theta0), z0])
    x = jnp.broadcast_to(row, (n + 2, 3))
    # simple shear without slip: a uniform u would start both walls at full slip
    y = jnp.concatenate([jnp.zeros(1), (jnp.arange(n) + 0.5) / n, jnp.ones(1)]).astype(one.dtype)
    x = x.at[:, 0].set(y)
    # P is linear in Theta at a fixed alpha
    logp = jnp.log(bulk1.pressure * theta0)
    return (x, logp), mu1 * jnp.sqrt(theta0)


#: Continuation stages of the default start (driver `Problem.path`) when Newton fails from the
#: homogeneous guess; the reference end of the path, inside the range where it converges
_STAGES = 8
_ALPHA_REF = 0.03  # alpha_mean / alpha_max at least this (0.0195 for alpha_max = 0.65)
_E_REF = 0.5  # restitution at least this
_RATIO_REF = 0.4  # d_p / gap at most this


def _path(t, flow: CouetteFlow, material: Material, bottom: Wall, top):
    """The inputs at `t` along the continuation path: from the reference flow (`t = 0`:
    `alpha_mean >= 0.03 alpha_max`, `e >= 0.5`, `d_p/gap <= 0.4`, where Newton converges from
    the homogeneous guess) to the target (`t = 1`, exactly). `alpha_mean` and `e` move
    geometrically (they span decades), `d_p/gap` linearly, through `gap`; the walls stay."""

    def geometric(target, ref):
        return jnp.where(t == 1, target, ref * (target / ref) ** t)

    a, e = flow.alpha_mean, material.e
    ratio = material.d_p / flow.gap
    ratio_ref = jnp.minimum(ratio, _RATIO_REF)
    gap = jnp.where(t == 1, flow.gap, material.d_p / (ratio_ref + t * (ratio - ratio_ref)))
    flow_t = dataclasses.replace(
        flow, alpha_mean=geometric(a, jnp.maximum(a, _ALPHA_REF * material.alpha_max)), gap=gap
    )
    material_t = dataclasses.replace(material, e=geometric(e, jnp.maximum(e, _E_REF)))
    return flow_t, material_t, bottom, top


def _specs(flow, material, bottom, top):
    """Every scalar input and its domain (:func:`~jaxbc._src.solvers.walls.check_specs`)."""
    return [
        Spec("wall_speed", flow.wall_speed, 0.0, lo_open=True),
        Spec("gap", flow.gap, 0.0, lo_open=True),
        *material_specs(material),
        Spec(
            "alpha_mean",
            flow.alpha_mean,
            0.0,
            material.alpha_max,
            lo_open=True,
            hi_open=True,
            hint="(the upper end is the material's alpha_max)",
        ),
        Spec("d_p / gap", lambda: ratio(material.d_p, flow.gap), 0.0, 0.5),
    ]


def _check_inputs(flow, material, bottom, top, n_cells, tol, max_iter):
    """Concrete inputs: `ValueError` naming a bad one. Traced: the mask of valid inputs."""
    check_arguments(
        n_cells,
        [("flow", flow, CouetteFlow), ("material", material, Material),
         ("bottom", bottom, Wall), ("top", top, Wall)],
    )  # fmt: skip
    ok = check_specs(_specs(flow, material, bottom, top) + control_specs(tol, max_iter))
    ok = ok & check_wall("bottom", bottom) & check_wall("top", top)
    return ok & check_specs([_driven(bottom, top)])


def _driven(bottom: Wall, top: Wall) -> Spec:
    """The walls' larger friction (`phi`, or `mu`: every method gives `phi' = 0` at `mu = 0`)
    must be positive: between two frictionless walls no stress reaches the flow, and every
    uniform velocity is a steady state (a singular Newton system, an arbitrary answer)."""

    def friction(w):
        return w.phi if w.phi is not None else w.mu

    def larger():
        return checked_pair(np.maximum, jnp.maximum, friction(bottom), friction(top))

    hint = (
        "Both walls are frictionless (mu = 0 or phi = 0): no stress reaches the flow, so the "
        "velocity is not unique. Give one wall mu > 0 or phi > 0."
    )
    return Spec("the walls' larger mu or phi", larger, 0.0, lo_open=True, hint=hint)


def solve_couette(
    flow: CouetteFlow,
    material: Material,
    bottom: Wall,
    top: Wall | None = None,
    *,
    n_cells: int = 64,
    tol: float | None = None,
    max_iter: int = 60,
    throw: bool = True,
) -> CouetteSolution:
    r"""Solve steady plane Couette flow between Johnson–Jackson walls (Eq. 27–31).

    The bottom wall (`y = 0`) is at rest, the top wall (`y = H`) moves at `U_w`. Both carry
    the slip condition (Eq. 31 with the collisional stress Eq. 30) and the energy condition
    (Eq. 28 with the dissipation Eq. 29), `phi` per wall as :class:`Wall` says (constant, or
    Eq. 41–44 from collision physics, with or without the spin correction Eq. 45–46). Bulk
    closures of Lun et al. (1984), see :mod:`jaxbc._src.solvers.closures`.

    Differentiable with respect to every array field of `flow`, `material` and the walls
    (`mu_w`, `e_w`, `phi`, `e`, `d_p`, `U_w`, `alpha_mean`, ...) by implicit
    differentiation of the converged discrete equations; jit- and vmap-able.

    Parameters
    ----------
    flow : CouetteFlow
        Wall speed `U_w > 0`, gap `H > 0`, mean volume fraction `0 < alpha_mean <
        alpha_max`.
    material : Material
        Particle restitution, diameter (`d_p <= H/2`), density, packing limit, `g0` choice.
    bottom, top : Wall
        Wall models; `top` defaults to `bottom`.
    n_cells : int
        Number of uniform cells, even, `>= 4` (static).
    tol : float, optional
        Newton tolerance on the max-norm of the scaled residual; default `1e-12` in float64,
        `1e-4` in float32 (may be traced).
    max_iter : int
        Newton iteration limit, accepted and rejected steps together (may be traced).
    throw : bool
        Raise :class:`CouetteConvergenceError` when the solve fails: eagerly, and under
        `jit`, `vmap` or `grad` from a runtime check in the compiled program (JAX reports
        it as a `jax.errors.JaxRuntimeError` whose text names the result code). With
        `throw=False` a failure is flagged instead.

    Returns
    -------
    CouetteSolution
        Profiles and wall values in SI units; `result` is the Newton solve's
        :class:`~jaxbc._src.solvers.results.RESULTS` code. A failed solve (returned with
        `throw=False`) has `converged = False`, its code and NaN profiles.

    Raises
    ------
    ValueError
        Before anything is compiled, for a concrete field of `flow`, `material` or a wall that
        is `None`, not a real number (a string, complex, a list), not finite, or out of range
        (naming the field and what it takes), a bad `n_cells`, `tol` or `max_iter`, a wall
        with `method="constant"` but no `phi`, or a `method`/`law` the wall terms reject,
        and for two frictionless walls (each `mu = 0` or `phi = 0`: no stress reaches the
        flow and its velocity is not unique). Values JAX knows while tracing (an eager
        `jax.grad` or `jax.jvp`) are checked the same way. Traced (under `jit`, `vmap`) such
        an entry gives `result = nonfinite` and NaN profiles instead, never `successful`.
    CouetteConvergenceError
        With `throw=True`, when the Newton solve fails; the message names the result
        (`max_steps_reached`, `line_search_failed`, `nonfinite`). Under `jit`/`vmap` it is
        raised when the program runs, as a `jax.errors.JaxRuntimeError` carrying its
        message.
    """
    top = None if top is None or top is bottom else top
    # top=None inside: one wall object for both walls lets the wall terms run once for both
    return solve(_Couette, (flow, material, bottom, top), n_cells=n_cells, tol=tol,
                 max_iter=max_iter, throw=throw)  # fmt: skip


class _Couette(Problem):
    """The Couette scene for the driver: inputs `(flow, material, bottom, top)`, `top` None
    for the bottom wall; everything in units of `H`, `U_w` and `rho_p` (see the module)."""

    name = "couette"
    title = "Couette"
    solution = CouetteSolution
    error = CouetteConvergenceError
    grid_fields = ("y",)

    def __init__(self, inputs, n_cells):
        super().__init__(inputs, n_cells)
        self.flow, self.material, self.bottom, top = inputs
        self.top = self.bottom if top is None else top
        self.mat = _unit_material(self.material, self.flow)

    @classmethod
    def check(cls, inputs, n_cells, tol, max_iter):
        flow, material, bottom, top = inputs
        top = bottom if top is None else top
        return _check_inputs(flow, material, bottom, top, n_cells, tol, max_iter)

    stages = _STAGES

    def initial(self):
        return _initial_guess(self.n_cells, self.mat, self.flow.alpha_mean)[0]

    def path(self, t):
        return _path(t, self.flow, self.material, self.bottom, self.inputs[3])

    def residual(self, xp):
        return self.residual_with_aux(xp)[0]

    def residual_with_aux(self, xp):
        return _residual(xp, self.mat, self.bottom, self.top, self.flow.alpha_mean)

    def noise(self, xp, d):
        return _noise(xp, d)

    def linear_solver(self):
        return _linear_solver(self.n_cells + 2, jnp.result_type(self.flow.alpha_mean))

    def step_size(self, dxp):
        return _step_size(dxp)

    def outputs(self, xp):
        return _dimensional(xp, self.flow, self.material, self.mat, self.bottom, self.top)


def _dimensional(xp, flow, material, mat, bottom, top):
    """The SI fields of :class:`CouetteSolution` from the unknowns."""
    x, logp = xp
    n = x.shape[0] - 2
    d = _discrete(x, mat)
    u, th, al = d.u, d.th, d.al
    (s_b, s_t), _ = _walls(d, mat, bottom, top)
    U, H = flow.wall_speed, flow.gap
    stress = material.rho_p * U**2
    h = 1.0 / n
    return dict(
        y=(jnp.arange(n, dtype=u.dtype) + 0.5) * h * H,
        u=u[1:-1] * U,
        theta=th[1:-1] * U**2,
        alpha=al[1:-1],
        u_wall=jnp.stack([u[0], u[-1]]) * U,
        theta_wall=jnp.stack([th[0], th[-1]]) * U**2,
        alpha_wall=jnp.stack([al[0], al[-1]]),
        slip=jnp.stack([u[0], u[-1] - 1.0]) * U,
        wall_shear_stress=jnp.stack([s_b, -s_t]) * stress,
        pressure=jnp.exp(logp) * stress,
    )


def energy_budget(
    solution: CouetteSolution,
    flow: CouetteFlow,
    material: Material,
    bottom: Wall,
    top: Wall | None = None,
) -> dict[str, jax.Array]:
    r"""Global fluctuation-energy budget per unit wall area (W/m^2).

    Returns `wall_work = U_w S_top` (work of the moving wall), `bulk_dissipation` (midpoint
    sum of `gamma` over the cells, as discretised), `wall_dissipation` `[D(0), D(H)]`
    (Eq. 29) and `imbalance = wall_work - bulk - sum(wall)`, zero to solver tolerance.

    Parameters
    ----------
    solution : CouetteSolution
        A solution of :func:`solve_couette`, possibly batched (leading axes, e.g. from
        `vmap`); a failed solve's NaN profiles give a NaN budget.
    flow : CouetteFlow
        The flow it was solved for (`wall_speed` and `gap` are used).
    material : Material
        The material it was solved for (closures of Lun et al. 1984 and `g0`).
    bottom, top : Wall
        The walls it was solved for; `top` defaults to `bottom`. Only `e_w` enters
        (`D`, Eq. 29).

    Returns
    -------
    dict of str to jax.Array
        `"wall_work"`, `"bulk_dissipation"` and `"imbalance"`, W/m^2, with the
        solution's batch shape (`()` for one solve); `"wall_dissipation"`, W/m^2,
        `[D(0), D(H)]` along a last axis of length 2. In the solution's floating dtype.

    Raises
    ------
    ValueError
        For concrete values out of the wall terms' ranges (:func:`jaxbc.wall_dissipation`,
        :func:`jaxbc.bagnold_g0`): a wall `e_w` outside `[0, 1]`, `rho_p <= 0`,
        `alpha_max` outside `(0, 1]`, or a wall `alpha` outside `[0, alpha_max)`
        (traced: NaN). Nothing checks that the inputs are those of the solve.
    """
    top = bottom if top is None else top
    h = flow.gap / solution.y.shape[-1]
    bulk = h * jnp.sum(dissipation_rate(solution.alpha, solution.theta, material), axis=-1)
    walls = wall_dissipations((bottom, top), solution.theta_wall, solution.alpha_wall, material)
    work = flow.wall_speed * solution.wall_shear_stress[..., 1]
    return dict(
        wall_work=work,
        bulk_dissipation=bulk,
        wall_dissipation=walls,
        imbalance=work - bulk - jnp.sum(walls, axis=-1),
    )
