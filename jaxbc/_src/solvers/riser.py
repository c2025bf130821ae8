r"""Steady, fully developed gas–solid flow up a vertical pipe with Johnson–Jackson walls.

The second scene on the shared core (after :mod:`jaxbc._src.solvers.couette`): the problem of
Sinclair & Jackson, AIChE J. 35 (1989) 1473–1486, a two-fluid kinetic-theory model of gas and
particles flowing upward in a pipe of radius `R`, fully developed (`d/dz = 0` except the
uniform axial pressure gradient `dp/dz`). Unknowns across the radius: gas axial velocity
`v_g(r)`, solids axial velocity `v_s(r)`, solids volume fraction `alpha(r)` and granular
temperature `Theta(r)`; `z` points up, gravity `g` down, `eps = 1 - alpha`.

Equations (per unit volume)::

    gas:     0 = -eps dp/dz + (1/r) d/dr(r eps mu_g dv_g/dr) - beta (v_g - v_s) - eps rho_g g
    solids:  0 = -alpha dp/dz + (1/r) d/dr(r mu_s dv_s/dr) + beta (v_g - v_s) - alpha rho_p g
    radial:  dP/dr = 0,  P = P(alpha, Theta)  (solids pressure uniform; the gas pressure does
             not vary across the radius in fully developed flow)
    energy:  0 = (1/r) d/dr(r kappa dTheta/dr) + mu_s (dv_s/dr)^2 - gamma - 3 beta Theta

`mu_g` is the laminar gas viscosity (as Sinclair & Jackson), `eps mu_g` the gas-phase
viscosity as MFiX writes it. `P`, `mu_s`, `kappa`, `gamma`: Lun et al. (1984) as MFiX's
`LUN_1984` (:mod:`jaxbc._src.solvers.closures`, shared with the Couette solver). `3 beta
Theta`: damping of the particle velocity fluctuations by the gas (viscous dissipation; MFiX's
`-3 F_gs Theta`; switch off with `Gas.damping=False`). No gas turbulence, no
fluctuation production by gas–particle slip.

Drag `beta` (kg/m^3/s), as MFiX writes it (`drag_gs`)::

    "wen_yu" (Wen & Yu, Chem. Eng. Prog. Symp. Ser. 62 (1966) 100):
        beta = (3/4) C_d rho_g eps alpha |v_g - v_s| eps^(-2.65) / d_p
        C_d  = 24/Re (1 + 0.15 Re^0.687) for Re < 1000, else 0.44;  Re = eps rho_g d_p |dv|/mu_g
    "gidaspow" (Gidaspow, Multiphase Flow and Fluidization, 1994; Ergun 1952 for eps <= 0.8):
        beta = 150 alpha^2 mu_g/(eps d_p^2) + 1.75 alpha rho_g |dv|/d_p    (eps <= 0.8)
        beta = Wen–Yu                                                      (eps >  0.8)
    "gidaspow_blend" (MFiX GIDASPOW_BLEND, Lathouwers & Bellan 2000): the two branches blended
        by w = 1/2 + arctan(262.5 (alpha - 0.2))/pi (smooth, better for Newton).

`|dv|` is regularised as `sqrt(dv^2 + (1e-12 U)^2)` (`U` the velocity unit) so the drag
is smooth at zero slip.

Boundary conditions: symmetry at the axis (zero gradients, zero flux through the axis face of
zero area). At the wall `r = R`: no slip for the gas; for the solids the Johnson–Jackson
slip and energy conditions with the core wall terms (:mod:`jaxbc._src.boundary`)::

    -mu_s dv_s/dr = S(v_s(R))                           (Eq. 31 with S from Eq. 30)
    kappa dTheta/dr = v_s(R) S - D                      (Eq. 28 with D from Eq. 29)

`phi` constant or from any jaxbc method (:class:`~jaxbc._src.solvers.walls.Wall`, shared
with the Couette solver); the spin correction uses `-dv_s/dr` (gradient into the flow).

Two modes (:class:`RiserFlow`): (a) the pressure gradient and the solids mass flux given, or
(b) the gas and solids mass fluxes given and the pressure gradient an unknown. Mass fluxes are
cross-section means, `W_s = (2/R^2) int rho_p alpha v_s r dr`, `W_g = (2/R^2) int rho_g eps
v_g r dr` (kg/m^2/s). The solids-pressure level (and in mode (b) the pressure gradient) are
global unknowns bordering the banded Jacobian, fixed by the flux constraints.

Discretisation: finite volumes on `N` uniform annular cells (`N` even), cell `i` on
`[i h, (i+1) h]`, `h = R/N`, of exact area `r_i h` per radian (`r_i` the centre).
Face fluxes are `r_f` times arithmetic means of cell properties times the centred gradient;
at the wall, the wall-face properties and the second-order one-sided gradient `(8 f_w - 9
f_{N-1} + f_{N-2})/(3h)`; the axis face carries none (`r_f = 0`). The shear production in a
cell is `sum over its faces of r_f tau_f (v_f - v_i)` (`v_f` the face velocity), so the
discrete balances telescope exactly (per radian, :func:`riser_budgets`)::

    R^2/2 (-dp/dz) = sum_i r_i h (eps_i rho_g + alpha_i rho_p) g + R (tau_g,w + S)
    sum_i prod_i + R (v_s(R) S - D) = sum_i r_i h (gamma_i + 3 beta_i Theta_i)

Both hold to the solver tolerance (tested to 1e-10). Unknowns `(v_g, v_s, log Theta,
logit(alpha/alpha_max))` on `N + 2` nodes (axis face, `N` cells, wall face; the axis row
is the second-order zero-gradient extrapolation `f_a = (9 f_0 - f_1)/8`) plus the border.
Scales: lengths `R`, densities `rho_p`, velocities `U = sqrt(g R)`. The Jacobian is banded
(bandwidth 2) and bordered (one or two global unknowns): 20 + q coloured JVPs and an `O(N)`
solve (:mod:`jaxbc._src.solvers.banded`), Newton with line search and pseudo-time
(:mod:`jaxbc._src.solvers.newton`), implicit derivatives with respect to every parameter.

Default start (:func:`solve_riser` without `initial`): grid sequencing. Up to 128 cells (mode
(b)) Newton starts from the homogeneous guess; finer grids are reached from that start on 16
cells by refinements of at most 8, each
level started from the previous solution interpolated (from the homogeneous guess Newton
failed on 256-1024 cells). Mode (a) begins with a mode-(b) solve on 16 cells at the gas flux
of a superficial velocity of five terminal velocities (or the homogeneous flow's), then mode
(a) from it (from the homogeneous guess it found no flow on 16-64 cells, or the slow steady
state with solids falling at the axis). Convergence: every residual row within `tol` of its
rounding-error bound, `4 eps` times the magnitudes it cancels from (a centred flux of a
flat profile errs by `eps c (|f_{i+1}| + |f_i|)/h`; relative to the flux divergence that
grows as `N^2`).

Failures: as :func:`~jaxbc._src.solvers.couette.solve_couette`: a
:class:`~jaxbc._src.solvers.results.RESULTS` code in :attr:`RiserSolution.result`, NaN
profiles when not converged, :class:`RiserConvergenceError` (a
:class:`~jaxbc._src.solvers.results.ConvergenceError`) with `throw=True`, eagerly and under
`jit`/`vmap` (a runtime check in the compiled program).

The scene is a :class:`~jaxbc._src.solvers.driver.Problem` (`_Riser`, whose `prepare` hook
makes the grid-sequenced start) solved by :func:`~jaxbc._src.solvers.driver.solve`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxbc._src.domain import check_choice
from jaxbc._src.pytree import pytree
from jaxbc._src.solvers import banded
from jaxbc._src.solvers.closures import (
    Material,
    dissipation_rate,
    lun_closures,
    shear_viscosity,
)
from jaxbc._src.solvers.compile import FUSION_OFF_OPTIONS
from jaxbc._src.solvers.driver import (
    ConvergenceError,
    Problem,
    Solution,
    solve,
)
from jaxbc._src.solvers.walls import (
    Spec,
    Wall,
    check_arguments,
    check_specs,
    check_wall,
    control_specs,
    material_specs,
    ratio,
    wall_dissipations,
    wall_terms,
)

__all__ = [
    "DRAG",
    "Gas",
    "RiserConvergenceError",
    "RiserFlow",
    "RiserSolution",
    "drag_coefficient",
    "riser_budgets",
    "solve_riser",
]

DRAG = ("wen_yu", "gidaspow", "gidaspow_blend")
"""Gas–solid drag correlations accepted as `drag=`.

Value: `('wen_yu', 'gidaspow', 'gidaspow_blend')`."""


@pytree(meta=("drag", "damping"))
class Gas:
    """Gas properties and the gas–solid interaction.

    Parameters
    ----------
    rho : float
        Gas density, kg/m^3 (> 0).
    mu : float
        Laminar gas viscosity, Pa s (> 0).
    drag : {"wen_yu", "gidaspow", "gidaspow_blend"}
        Drag law as MFiX writes it (see the module; static).
    damping : bool
        Include the viscous damping `3 beta Theta` of the fluctuations (static).

    Raises
    ------
    ValueError
        For an unknown `drag`. `rho` and `mu` are not checked here: :func:`solve_riser`
        raises it for concrete values out of range (and `rho >= rho_p`).
    """

    rho: Any = 1.2
    mu: Any = 1.8e-5
    drag: str = "wen_yu"
    damping: bool = True

    def __post_init__(self):
        check_choice("drag", self.drag, DRAG)


@pytree(meta=("geometry",))
class RiserFlow:
    """Pipe (or planar channel) and operating point; give exactly one of
    `pressure_gradient` and `gas_flux`.

    Parameters
    ----------
    radius : float
        Pipe radius `R`, m (`geometry="pipe"`; unused for a channel).
    solids_flux : float
        Cross-section mean solids mass flux `W_s > 0`, kg/m^2/s (upward).
    pressure_gradient : float, optional
        `dp/dz < 0` in Pa/m (mode (a)); the gas flux is then an output.
    gas_flux : float, optional
        Cross-section mean gas mass flux `W_g > 0`, kg/m^2/s (mode (b)); the pressure
        gradient is then an unknown.
    gravity : float
        `g > 0`, m/s^2.
    half_width : float, optional
        Half-width `a` of a planar channel (slab) between two walls at `x = +-a`, m; required
        with `geometry="channel"`.
    geometry : {"pipe", "channel"}
        `"pipe"` (the default, cylindrical coordinates) or `"channel"` (a slab, planar
        coordinates; fluxes are means over the gap, budgets per unit depth; static).

    Raises
    ------
    ValueError
        For an unknown `geometry`. Nothing else is checked here: :func:`solve_riser` raises
        it for concrete fields out of range (naming the field and its range), for both or
        neither of `pressure_gradient` and `gas_flux`, and for a channel without
        `half_width`.
    """

    radius: Any = 0.015
    solids_flux: Any = 20.0
    pressure_gradient: Any = None
    gas_flux: Any = None
    gravity: Any = 9.81
    half_width: Any = None
    geometry: str = "pipe"

    def __post_init__(self):
        check_choice("geometry", self.geometry, ("pipe", "channel"))

    @property
    def channel(self) -> bool:
        """A planar channel (slab), not a pipe."""
        return self.geometry == "channel"

    @property
    def length(self) -> Any:
        """The length unit: the pipe radius or the channel half-width."""
        return self.half_width if self.channel else self.radius

    @property
    def mode(self) -> str:
        """`"pressure"` (mode (a)) or `"fluxes"` (mode (b))."""
        return "fluxes" if self.pressure_gradient is None else "pressure"


@pytree
class RiserSolution(Solution):
    """Converged riser profiles (SI units).

    `r, gas_velocity, solids_velocity, theta, alpha`: cell centres and cell values, shape
    `(N,)`; `solids_flux_profile = rho_p alpha v_s` (kg/m^2/s). `axis`: the values
    `[v_g, v_s, Theta, alpha]` extrapolated to `r = 0`. Wall values: `slip` (`v_s(R)`,
    the gas does not slip), `theta_wall`, `alpha_wall`; `gas_wall_shear_stress` `=
    -eps mu_g dv_g/dr` and `solids_wall_shear_stress` `= S` (Eq. 30) are the stresses the
    phases exert on the wall, upward positive. `pressure_gradient`: `dp/dz` (given or
    solved); `solids_pressure`: the uniform `P`; `gas_flux`, `solids_flux`: the cross-
    section means. `converged`, `iterations`, `residual`, `result` as for Couette; when
    not converged every profile and value is NaN.

    Built by :func:`solve_riser` (a frozen dataclass registered as a JAX pytree, every field a
    leaf); the fields are its constructor's parameters, the last four (the Newton outcome, from
    :class:`~jaxbc._src.solvers.driver.Solution`) keyword-only. The shapes below are those of one
    solve: a solve under `vmap` adds the batch axes in front. Floating fields have the
    floating dtype of the inputs (`float64` only with `jax_enable_x64`).

    Parameters
    ----------
    r : jax.Array
        Cell centres `(i + 1/2) R / N`, m, shape `(N,)` (finite even when not converged).
    gas_velocity : jax.Array
        Gas axial velocity `v_g` in the cells, m/s, shape `(N,)`.
    solids_velocity : jax.Array
        Solids axial velocity `v_s` in the cells, m/s, shape `(N,)`.
    theta : jax.Array
        Granular temperature in the cells, m^2/s^2, shape `(N,)`.
    alpha : jax.Array
        Solids volume fraction in the cells, shape `(N,)`, `0 < alpha < alpha_max`.
    solids_flux_profile : jax.Array
        `rho_p alpha v_s` in the cells, kg/m^2/s, shape `(N,)`.
    axis : jax.Array
        `[v_g, v_s, Theta, alpha]` extrapolated to `r = 0` (m/s, m/s, m^2/s^2, -),
        shape `(4,)`.
    slip : jax.Array
        Solids slip velocity `v_s(R)` at the wall, m/s, shape `()`.
    theta_wall : jax.Array
        Granular temperature at the wall face, m^2/s^2, shape `()`.
    alpha_wall : jax.Array
        Solids volume fraction at the wall face, shape `()`.
    gas_wall_shear_stress : jax.Array
        `-eps mu_g dv_g/dr` at the wall, Pa, shape `()` (upward positive).
    solids_wall_shear_stress : jax.Array
        `S` (Eq. 30) at the wall, Pa, shape `()` (upward positive).
    pressure_gradient : jax.Array
        `dp/dz` (given in mode (a), solved for in mode (b)), Pa/m, shape `()`.
    solids_pressure : jax.Array
        Uniform solids pressure `P` (Lun et al. 1984), Pa, shape `()`.
    gas_flux : jax.Array
        Cross-section mean gas mass flux `W_g`, kg/m^2/s, shape `()`.
    solids_flux : jax.Array
        Cross-section mean solids mass flux `W_s`, kg/m^2/s, shape `()`.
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
        Never: the fields are not checked (the class only holds :func:`solve_riser`'s
        outcome, which raises :class:`RiserConvergenceError` itself).
    """

    r: jax.Array
    gas_velocity: jax.Array
    solids_velocity: jax.Array
    theta: jax.Array
    alpha: jax.Array
    solids_flux_profile: jax.Array
    axis: jax.Array
    slip: jax.Array
    theta_wall: jax.Array
    alpha_wall: jax.Array
    gas_wall_shear_stress: jax.Array
    solids_wall_shear_stress: jax.Array
    pressure_gradient: jax.Array
    solids_pressure: jax.Array
    gas_flux: jax.Array
    solids_flux: jax.Array


class RiserConvergenceError(ConvergenceError):
    """Raised with `throw=True` when the riser solve fails: a :class:`ConvergenceError`.

    Catch :class:`ConvergenceError` for any scene. Under `jit`/`vmap` JAX reports it as a
    `jax.errors.JaxRuntimeError` carrying its message (see
    :class:`~jaxbc._src.solvers.results.ConvergenceError`).

    Parameters
    ----------
    message : str
        The scene, the result code and its explanation.
    result : RESULTS
        Why (the first failing code of a batch).
    solution : RiserSolution or None
        The flagged, NaN-filled solution (`None` when raised inside a compiled program).

    Attributes
    ----------
    result : RESULTS
        As given.
    solution : RiserSolution or None
        As given.
    """


# ----------------------------------------------------------------------------------------------
# Drag


def drag_coefficient(alpha, slip, gas: Gas, material: Material, *, slip_floor=0.0) -> jax.Array:
    r"""Gas–solid momentum exchange coefficient `beta` (kg/m^3/s), as MFiX writes it.

    Parameters
    ----------
    alpha : array_like
        Solids volume fraction, `0 <= alpha < 1` (not checked).
    slip : array_like
        Gas–solid relative velocity `v_g - v_s` (m/s); only `|slip|` enters.
    gas : Gas
        Gas density, viscosity and `drag` law (`"wen_yu"`, `"gidaspow"`,
        `"gidaspow_blend"`; formulas in the module docstring).
    material : Material
        Particle diameter.
    slip_floor : float
        `|slip|` is taken as `sqrt(slip^2 + slip_floor^2)` (smooth at zero slip).

    Returns
    -------
    jax.Array
        `beta >= 0`, kg/m^3/s, of the broadcast shape of `alpha`, `slip` and the
        array fields of `gas` and `material` used, in their floating dtype.

    Raises
    ------
    ValueError
        Never: nothing is checked (the function is the solver's inner kernel). Zero slip is
        fine (finite `beta`, no `1/|slip|`); out-of-domain values give non-physical
        numbers instead: `alpha = 1` gives NaN (`"gidaspow"`: `inf`), `alpha > 1` NaN
        (`"gidaspow"`: a negative `beta`), `d_p = 0` or `rho = 0` `inf`/NaN. An
        unknown `drag` cannot occur (:class:`Gas` rejects it).
    """
    eps = 1.0 - alpha
    d_p = material.d_p
    vrel = jnp.sqrt(slip * slip + slip_floor**2)

    def wen_yu():
        re = eps * gas.rho * d_p * vrel / gas.mu
        # C_d |dv| = 24 mu/(eps rho d) (1 + 0.15 Re^0.687) below Re = 1000 (no 1/|dv| at 0)
        cd_v = jnp.where(
            re < 1000.0,
            24.0 * gas.mu / (eps * gas.rho * d_p) * (1.0 + 0.15 * re**0.687),
            0.44 * vrel,
        )
        return 0.75 * cd_v * gas.rho * eps * alpha * eps**-2.65 / d_p

    def ergun():
        return 150.0 * alpha**2 * gas.mu / (eps * d_p**2) + 1.75 * alpha * gas.rho * vrel / d_p

    if gas.drag == "wen_yu":
        return wen_yu()
    if gas.drag == "gidaspow":
        return jnp.where(eps <= 0.8, ergun(), wen_yu())
    w = 0.5 + jnp.arctan(262.5 * (alpha - 0.2)) / math.pi
    return w * ergun() + (1.0 - w) * wen_yu()


# ----------------------------------------------------------------------------------------------
# Discretisation, in units of R, rho_p and U = sqrt(g R) (so g = 1).


_SLIP_FLOOR = 1e-12  # |v_g - v_s| floor in units of U (smooth drag at zero slip)


def _units(flow: RiserFlow, gas: Gas, material: Material):
    """Unit material and gas, and the scales `(U, stress = rho_p g R)`."""
    return _scales(flow.length, flow.gravity, gas, material)


def _scales(R, g, gas: Gas, material: Material):
    """:func:`_units` for a length unit `R` and gravity `g` (every scene of this model)."""
    U = jnp.sqrt(g * R)
    mat = dataclasses.replace(material, rho_p=1.0, d_p=material.d_p / R)
    ug = Gas(rho=gas.rho / material.rho_p, mu=gas.mu / (material.rho_p * U * R), drag=gas.drag,
             damping=gas.damping)  # fmt: skip
    return mat, ug, U, material.rho_p * g * R


def _state(x, mat: Material):
    """`(v_g, v_s, Theta, alpha)` from `(v_g, v_s, log Theta, logit(alpha/alpha_max))`."""
    return x[:, 0], x[:, 1], jnp.exp(x[:, 2]), mat.alpha_max * jax.nn.sigmoid(x[:, 3])


def _geometry(n, dtype, channel=False):
    h = 1.0 / n
    rc = (jnp.arange(n, dtype=dtype) + 0.5) * h  # cell centres
    if channel:  # planar: unit face areas, cell volumes h (per unit depth)
        return h, rc, jnp.ones(n + 1, dtype), jnp.full((n,), h, dtype)
    rf = jnp.arange(n + 1, dtype=dtype) * h  # faces, axis (0) to wall (1)
    return h, rc, rf, rc * h  # cell areas per radian


def _fields(x, mat: Material, ug: Gas, channel=False):
    """Face fluxes (per unit face length, times `r_f`) and cell quantities."""
    n = x.shape[0] - 2
    h, rc, rf, vol = _geometry(n, x.dtype, channel)
    vg, vs, th, al = _state(x, mat)
    cells = slice(1, n + 1)
    bulk = lun_closures(al, th, mat)  # every closure from one g0, on every row
    mu_s, ka = bulk.viscosity, bulk.conductivity
    mu_g = (1.0 - al) * ug.mu

    def wall_grad(f):  # d/dr at r = R, wall face at 0, cells at h/2, 3h/2 inward
        return (8.0 * f[-1] - 9.0 * f[-2] + f[-3]) / (3.0 * h)

    def face_flux(coef, f):  # coef df/dr on the N + 1 faces; the axis face carries r_f = 0
        c, fc = coef[cells], f[cells]
        inner = 0.5 * (c[1:] + c[:-1]) * (fc[1:] - fc[:-1]) / h
        zero = jnp.zeros((1,), x.dtype)
        return jnp.concatenate([zero, inner, (coef[-1] * wall_grad(f))[None]])

    tau_g = face_flux(mu_g, vg)
    tau_s = face_flux(mu_s, vs)
    q = -face_flux(ka, th)  # conductive flux, +r
    vs_face = jnp.concatenate([vs[1:2], 0.5 * (vs[2 : n + 1] + vs[1:n]), vs[-1:]])
    return dict(
        h=h, rc=rc, rf=rf, vol=vol, vg=vg, vs=vs, th=th, al=al, tau_g=tau_g, tau_s=tau_s, q=q,
        vs_face=vs_face, dvs_wall=wall_grad(vs), cells=cells, bulk=bulk, mu_g=mu_g,
    )  # fmt: skip


def _wall_terms(f, mat, wall):
    at = lambda a: a[-1:]  # noqa: E731
    s, d = wall_terms((wall,), at(f["vs"]), at(f["th"]), at(f["al"]), -f["dvs_wall"][None], mat,
                      contact=at(f["bulk"].contact))  # fmt: skip
    return s[0], d[0]


def _cell_sources(f, mat, ug, dpdz):
    """Per-volume sources in the cells: gas and solids momentum, collisional + drag sinks."""
    c = f["cells"]
    vg, vs, th, al = f["vg"][c], f["vs"][c], f["th"][c], f["al"][c]
    eps = 1.0 - al
    beta = drag_coefficient(al, vg - vs, ug, mat, slip_floor=_SLIP_FLOOR)
    drag = beta * (vg - vs)
    src_g = -eps * dpdz - drag - eps * ug.rho
    src_s = -al * dpdz + drag - al
    sink = f["bulk"].dissipation[c]
    damp = 3.0 * beta * th if ug.damping else jnp.zeros_like(th)
    return src_g, src_s, sink, damp, beta


def _production(f):
    """Shear production per cell, `sum over faces of r_f tau_f (v_f - v_i)` (telescoping)."""
    c, rf, tau, vf = f["cells"], f["rf"], f["tau_s"], f["vs_face"]
    vs = f["vs"][c]
    return rf[1:] * tau[1:] * (vf[1:] - vs) + rf[:-1] * tau[:-1] * (vs - vf[:-1])


def _section(channel):
    """The section's area in units (`1/2` per radian of a pipe, `1` for a half channel)."""
    return 1.0 if channel else 0.5


def _fluxes_mean(f, ug, channel=False):
    """Cross-section mean solids and gas mass fluxes (units rho_p U), midpoint rule."""
    c, vol, w = f["cells"], f["vol"], 1.0 / _section(channel)
    al, vs, vg = f["al"][c], f["vs"][c], f["vg"][c]
    return w * jnp.sum(vol * al * vs), w * jnp.sum(vol * ug.rho * (1.0 - al) * vg)


def _residual(xp, mat, ug, wall, targets, dpdz_given, n_border, channel=False):
    """Scaled residuals shaped like the unknowns `(x, p)`, `p = [log P(, dp/dz)]`, and the
    fields they come from (:func:`_fields`, for :func:`_noise`)."""
    x, p = xp
    logp = p[0]
    dpdz = p[1] if n_border == 2 else dpdz_given
    f = _fields(x, mat, ug, channel)
    c, rf, vol = f["cells"], f["rf"], f["vol"]
    src_g, src_s, sink, damp, _ = _cell_sources(f, mat, ug, dpdz)
    prod = _production(f)
    rq = rf * f["q"]
    rtg, rts = rf * f["tau_g"], rf * f["tau_s"]
    # Cell rows relative to the magnitude of their terms (a banded, exactly differentiated row
    # weight): roundoff then stays at machine precision on every grid, and with a fixed scale
    # the collapsed state Theta -> 0, where the energy terms vanish, would attract the search.
    eps = 1.0 - f["al"][c]
    drag = jnp.abs(src_s + f["al"][c] * (dpdz + 1.0))
    m_g = (jnp.abs(rtg[1:]) + jnp.abs(rtg[:-1])) / vol + eps * (jnp.abs(dpdz) + ug.rho) + drag
    m_s = (jnp.abs(rts[1:]) + jnp.abs(rts[:-1])) / vol + f["al"][c] * (jnp.abs(dpdz) + 1.0)
    mom_g = ((rtg[1:] - rtg[:-1]) / vol + src_g) / m_g
    mom_s = ((rts[1:] - rts[:-1]) / vol + src_s) / (m_s + drag)
    energy = -(rq[1:] - rq[:-1]) + prod - vol * (sink + damp)
    e_cell = jnp.abs(rq[1:]) + jnp.abs(rq[:-1]) + jnp.abs(prod) + vol * (sink + damp)
    log_p = jnp.log(f["bulk"].pressure) - logp

    s, d = _wall_terms(f, mat, wall)
    wall_row = jnp.stack(
        [
            f["vg"][-1],
            f["tau_s"][-1] + s,
            (-f["q"][-1] - (f["vs"][-1] * s - d))
            / (jnp.abs(f["q"][-1]) + jnp.abs(f["vs"][-1] * s) + d),
            log_p[-1],
        ]
    )
    xa = x[0]
    axis_row = xa - (9.0 * x[1] - x[2]) / 8.0
    cell = jnp.stack([mom_g, mom_s, energy / e_cell, log_p[c]], axis=1)
    r = jnp.concatenate([axis_row[None], cell, wall_row[None]])
    ws, wg = _fluxes_mean(f, ug, channel)
    border = [ws / targets[0] - 1.0]
    if n_border == 2:
        border.append(wg / targets[1] - 1.0)
    arrays = {k: v for k, v in f.items() if k not in ("cells", "h")}  # aux holds arrays only
    return (r, jnp.stack(border)), arrays


_ROUNDING = 4.0  # safety factor on the first-order rounding-error bound of the residual


def _noise(xp, f, mat, ug, targets, dpdz_given, n_border, channel=False):
    """A bound on the rounding error of each residual entry (shaped like :func:`_residual`),
    from the fields `f` the residual computed at `xp`.

    Machine epsilon times the magnitudes the entry cancels from: a centred flux `c (f_{i+1}
    - f_i)/h` errs by `eps c (|f_{i+1}| + |f_i|)/h`, large where a profile is flat (near the
    axis, a nearly plug flow), and that error grows as `N^2` relative to the flux divergence.
    Newton stops when every entry is within `tol` of its bound (`newton_solve(noise=...)`).
    """
    x, p = xp
    dpdz = p[1] if n_border == 2 else dpdz_given
    eps = jnp.finfo(x.dtype).eps
    n = x.shape[0] - 2
    f = dict(f, cells=slice(1, n + 1), h=1.0 / n)
    c, rf, vol, h = f["cells"], f["rf"], f["vol"], f["h"]
    al, th = f["al"], f["th"]
    coefs = dict(g=f["mu_g"], s=f["bulk"].viscosity, q=f["bulk"].conductivity)

    def spread(coef, v):  # rf * (rounding magnitude of coef df/dr) on the N + 1 faces
        cc, a = coef[c], jnp.abs(v)
        inner = 0.5 * (cc[1:] + cc[:-1]) * (a[c][1:] + a[c][:-1]) / h
        wall_face = coef[-1] * (8.0 * a[-1] + 9.0 * a[-2] + a[-3]) / (3.0 * h)
        return rf * jnp.concatenate([jnp.zeros(1, x.dtype), inner, wall_face[None]])

    e_g, e_s, e_q = spread(coefs["g"], f["vg"]), spread(coefs["s"], f["vs"]), spread(coefs["q"], th)
    # the row scales of _residual (their own rounding is relative, eps)
    src_g, src_s, sink, damp, _ = _cell_sources(f, mat, ug, dpdz)
    rtg, rts, rq = rf * f["tau_g"], rf * f["tau_s"], rf * f["q"]
    a_c = al[c]
    drag = jnp.abs(src_s + a_c * (dpdz + 1.0))
    m_g = (
        (jnp.abs(rtg[1:]) + jnp.abs(rtg[:-1])) / vol + (1.0 - a_c) * (jnp.abs(dpdz) + ug.rho) + drag
    )
    m_s = (jnp.abs(rts[1:]) + jnp.abs(rts[:-1])) / vol + a_c * (jnp.abs(dpdz) + 1.0) + drag
    prod = _production(f)
    vs, vf = f["vs"][c], f["vs_face"]
    e_prod = rf[1:] * jnp.abs(f["tau_s"][1:]) * (jnp.abs(vf[1:]) + jnp.abs(vs)) + rf[:-1] * jnp.abs(
        f["tau_s"][:-1]
    ) * (jnp.abs(vs) + jnp.abs(vf[:-1]))
    e_cell = jnp.abs(rq[1:]) + jnp.abs(rq[:-1]) + jnp.abs(prod) + vol * (sink + damp)
    logp = jnp.abs(jnp.log(f["bulk"].pressure)) + 1.0
    cell = jnp.stack(
        [
            (e_g[1:] + e_g[:-1]) / (vol * m_g) + 1.0,
            (e_s[1:] + e_s[:-1]) / (vol * m_s) + 1.0,
            (e_q[1:] + e_q[:-1] + e_prod) / e_cell + 1.0,
            logp[c],
        ],
        axis=1,
    )
    # the wall terms S, D by what balances them at the root (|tau_s|, |q|): evaluating them
    # again would trace the specularity a second time into the Newton loop
    s = jnp.abs(f["tau_s"][-1])
    q_w = 2.0 * jnp.abs(f["q"][-1]) + jnp.abs(f["vs"][-1]) * s
    wall_row = jnp.stack(
        [jnp.abs(f["vg"][-2]), e_s[-1] + jnp.abs(s), e_q[-1] / q_w + 1.0, logp[-1]]
    )
    axis_row = jnp.abs(x[0]) + (9.0 * jnp.abs(x[1]) + jnp.abs(x[2])) / 8.0
    r = jnp.concatenate([axis_row[None], cell, wall_row[None]])
    w = 1.0 / _section(channel)
    ws_terms = w * jnp.sum(vol * jnp.abs(a_c * vs)) / jnp.abs(targets[0]) + 1.0
    border = [ws_terms]
    if n_border == 2:
        vg = f["vg"][c]
        border.append(w * jnp.sum(vol * ug.rho * (1.0 - a_c) * jnp.abs(vg)) / targets[1] + 1.0)
    return _ROUNDING * eps * r, _ROUNDING * eps * jnp.stack(border)


_BANDWIDTH = 2
_NVAR = 4


def _linear_solver(rows: int, n_border: int, dtype) -> banded.BorderedNewtonSolver:
    """`(J - sigma D) dx = rhs`, `D = |J_ii|` on the cell momentum and energy rows."""
    transient = np.zeros((rows, _NVAR))
    transient[1:-1, :3] = 1.0
    return banded.BorderedNewtonSolver((rows, _NVAR), n_border, _BANDWIDTH, transient, dtype)


def _step_size(xp):
    """Largest change of a log variable (velocities are unbounded and not capped)."""
    dx, dp = xp
    return jnp.maximum(jnp.max(jnp.abs(dx[:, 2:])), jnp.abs(dp[0]))


def _bisect(fun, lo, hi, steps=60):
    """Root of an increasing scalar `fun` on `[lo, hi]` (the end if there is none)."""

    def body(_, ab):
        a, b = ab
        m = 0.5 * (a + b)
        up = fun(m) > 0
        return jnp.where(up, a, m), jnp.where(up, m, b)

    a, b = jax.lax.fori_loop(0, steps, body, (lo, hi))
    return 0.5 * (a + b)


def _buoyant_weight(a, ug):
    """The solids' weight less their buoyancy per unit volume, in units (drag carries it)."""
    return a * (1.0 - a) * (1.0 - ug.rho)


def _drag_force(a, dv, ug, mat):
    """`beta dv` per unit volume, in units."""
    return drag_coefficient(a, dv, ug, mat, slip_floor=_SLIP_FLOOR) * dv


def _initial_guess(n, mat, ug, ws, wg, dpdz, mode):
    """Uniform `alpha` and `Theta` of the homogeneous flow (drag carries the solids' weight),
    a parabolic `v_s` and a gas velocity with a wall layer of the drag length `sqrt(mu_g /
    beta)`; all in units."""
    dtype = jnp.result_type(ws, float)
    a0, vs0, dv0, theta0, delta, z0, p = _homogeneous(mat, ug, ws, wg, dpdz, mode)
    h = 1.0 / n
    r = jnp.concatenate([jnp.zeros(1), (jnp.arange(n) + 0.5) * h, jnp.ones(1)]).astype(dtype)
    vs = vs0 * (1.0 + 0.3 * (1.0 - 2.0 * r**2))
    delta = jnp.clip(delta, 2.0 * h, 0.2)
    vg = (vs + dv0) * jnp.tanh((1.0 - r) / delta)
    x = jnp.stack([vg, vs, jnp.full_like(r, jnp.log(theta0)), jnp.full_like(r, z0)], axis=1)
    return x, p


def _homogeneous(mat, ug, ws, wg, dpdz, mode):
    """The homogeneous flow in which drag carries the solids' weight, in units: `(alpha,
    v_s, v_g - v_s, Theta, drag length sqrt(mu_g / beta), logit(alpha/alpha_max), border
    unknowns [log P(, dp/dz)])` (the start of :func:`_initial_guess`)."""
    dtype = jnp.result_type(ws, float)
    amax = mat.alpha_max
    buoy = lambda a: _buoyant_weight(a, ug)  # noqa: E731
    drag = lambda a, dv: _drag_force(a, dv, ug, mat)  # noqa: E731
    if mode == "fluxes":
        ug_sup = wg / ug.rho

        def excess(la):  # drag at the homogeneous slip minus the weight it must carry
            a = jnp.exp(la)
            return drag(a, ug_sup / (1.0 - a) - ws / a) - buoy(a)

        a0 = jnp.exp(_bisect(excess, jnp.log(jnp.asarray(1e-7, dtype)), jnp.log(0.5 * amax)))
        a0 = jnp.clip(a0, 1e-7, 0.5 * amax)
        vs0 = ws / a0
        dv0 = ug_sup / (1.0 - a0) - vs0
        dpdz0 = -((1.0 - a0) * ug.rho + a0)
    else:
        a0 = jnp.clip((-dpdz - ug.rho) / (1.0 - ug.rho), 1e-7, 0.5 * amax)
        vs0 = ws / a0
        big = jnp.asarray(1e3, dtype)
        dv0 = _bisect(lambda dv: drag(a0, dv) - buoy(a0), jnp.zeros((), dtype), big)
        dpdz0 = dpdz
    beta0 = drag_coefficient(a0, dv0, ug, mat, slip_floor=_SLIP_FLOOR)
    # Theta from shear production ~ mu_s (v_s/R)^2 against the damping 3 beta Theta
    # Theta: of the order of the squared velocity scales (from above: a guess far below the
    # root leads Newton to the collapsed state Theta -> 0 when dp/dz is given)
    theta0 = vs0**2 + dv0**2
    z0 = jnp.log(a0 / (amax - a0))
    logp = jnp.log(lun_closures(a0, theta0, mat).pressure)
    p = jnp.stack([logp, dpdz0]) if mode == "fluxes" else logp[None]
    return a0, vs0, dv0, theta0, jnp.sqrt(ug.mu / beta0), z0, p


def _from_solution(init: RiserSolution, flow, material, U, stress, mode, n):
    """Unknowns from a previous solution (continuation, grid sequencing), in units, on `n`
    cells: interpolated linearly in `r` from the nodes of `init` (axis, its cells, wall), in
    the variables of the unknowns (velocities, `log Theta`, `logit(alpha/alpha_max)`)."""
    ax = init.axis
    vg = jnp.concatenate([ax[:1], init.gas_velocity, jnp.zeros(1, ax.dtype)]) / U
    vs = jnp.concatenate([ax[1:2], init.solids_velocity, init.slip[None]]) / U
    th = jnp.concatenate([ax[2:3], init.theta, init.theta_wall[None]]) / U**2
    al = jnp.concatenate([ax[3:4], init.alpha, init.alpha_wall[None]])
    z = jnp.log(al / (material.alpha_max - al))
    x = jnp.stack([vg, vs, jnp.log(th), z], axis=1)
    m = init.r.shape[-1]
    if m != n:
        node = lambda k: jnp.concatenate(  # noqa: E731
            [jnp.zeros(1), (jnp.arange(k) + 0.5) / k, jnp.ones(1)]
        ).astype(x.dtype)
        x = jax.vmap(lambda col: jnp.interp(node(n), node(m), col), in_axes=1, out_axes=1)(x)
    logp = jnp.log(init.solids_pressure / stress)
    dpdz = init.pressure_gradient / (material.rho_p * flow.gravity)
    return x, (jnp.stack([logp, dpdz]) if mode == "fluxes" else logp[None])


def _equations(flow, gas, material, wall, n):
    """The residual, its linear solver and what the initial guess needs, in units."""
    mat, ug, U, stress = _units(flow, gas, material)
    ws = flow.solids_flux / (material.rho_p * U)
    if flow.mode == "fluxes":
        wg = flow.gas_flux / (material.rho_p * U)
        targets, dpdz, n_border = jnp.stack([ws, wg]), None, 2
    else:
        wg = None
        targets, n_border = ws[None], 1
        dpdz = flow.pressure_gradient / (material.rho_p * flow.gravity)

    def fun(xp):  # (residual, the fields it comes from)
        return _residual(xp, mat, ug, wall, targets, dpdz, n_border, flow.channel)

    def noise(xp, f):
        return _noise(xp, f, mat, ug, targets, dpdz, n_border, flow.channel)

    linear_solver = _linear_solver(n + 2, n_border, jnp.result_type(ws))
    return fun, linear_solver, (mat, ug, U, stress, ws, wg, dpdz, noise)


def _dimensional(xp, flow, gas, material, wall):
    """The SI fields of :class:`RiserSolution` from the unknowns."""
    x, p = xp
    mat, ug, U, stress = _units(flow, gas, material)
    f = _fields(x, mat, ug, flow.channel)
    s, _ = _wall_terms(f, mat, wall)
    c = f["cells"]
    if flow.mode == "fluxes":
        dpdz = p[1] * material.rho_p * flow.gravity
    else:
        dpdz = jnp.asarray(flow.pressure_gradient, x.dtype)
    ws, wg = _fluxes_mean(f, ug, flow.channel)
    vg, vs, th, al = f["vg"], f["vs"], f["th"], f["al"]
    out = dict(
        gas_velocity=vg[c] * U,
        solids_velocity=vs[c] * U,
        theta=th[c] * U**2,
        alpha=al[c],
        solids_flux_profile=material.rho_p * al[c] * vs[c] * U,
        axis=jnp.stack([vg[0] * U, vs[0] * U, th[0] * U**2, al[0]]),
        slip=vs[-1] * U,
        theta_wall=th[-1] * U**2,
        alpha_wall=al[-1],
        gas_wall_shear_stress=-f["tau_g"][-1] * stress,
        solids_wall_shear_stress=s * stress,
        pressure_gradient=dpdz,
        solids_pressure=jnp.exp(p[0]) * stress,
        gas_flux=wg * material.rho_p * U,
        solids_flux=ws * material.rho_p * U,
    )
    return dict(r=f["rc"] * flow.length, **out)


def _specs(flow, gas, material, sizes=None):
    """Every scalar input and its domain (:func:`~jaxbc._src.solvers.walls.check_specs`);
    `sizes`: the `(name, value)` of each length of the section (default the pipe's radius
    or the channel's half-width), each `>= 10 d_p`."""
    if sizes is None:
        sizes = [("half_width" if flow.channel else "radius", flow.length)]
    specs = [Spec(name, value, 0.0, lo_open=True) for name, value in sizes] + [
        Spec("solids_flux", flow.solids_flux, 0.0, lo_open=True),
        Spec("gravity", flow.gravity, 0.0, lo_open=True),
    ]
    if flow.gas_flux is not None:
        specs.append(Spec("gas_flux", flow.gas_flux, 0.0, lo_open=True))
    if flow.pressure_gradient is not None:
        specs.append(Spec("pressure_gradient", flow.pressure_gradient, -np.inf, 0.0,
                          hi_open=True))  # fmt: skip
    specs += [
        Spec("gas.rho", gas.rho, 0.0, lo_open=True),
        Spec("gas.mu", gas.mu, 0.0, lo_open=True),
        *material_specs(material),
        Spec("gas.rho / rho_p", lambda: ratio(gas.rho, material.rho_p), 0.0, 1.0, hi_open=True),
    ]
    return specs + [
        Spec(f"d_p / {name}", lambda v=value: ratio(material.d_p, v), 0.0, 0.1)
        for name, value in sizes
    ]


def _check_inputs(flow, gas, material, wall, n_cells, tol, max_iter):
    """Concrete inputs: `ValueError` naming a bad one. Traced: the mask of valid inputs."""
    check_arguments(
        n_cells,
        [("flow", flow, RiserFlow), ("gas", gas, Gas), ("material", material, Material),
         ("wall", wall, Wall)],
    )  # fmt: skip
    if (flow.pressure_gradient is None) == (flow.gas_flux is None):
        raise ValueError(
            "RiserFlow: give exactly one of pressure_gradient (mode a: dp/dz and the solids "
            "flux) and gas_flux (mode b: both mass fluxes, dp/dz solved for)."
        )
    ok = check_specs(_specs(flow, gas, material) + control_specs(tol, max_iter))
    return ok & check_wall("wall", wall)


def solve_riser(
    flow: RiserFlow,
    gas: Gas,
    material: Material,
    wall: Wall,
    *,
    n_cells: int = 100,
    tol: float | None = None,
    max_iter: int = 100,
    throw: bool = True,
    initial: RiserSolution | None = None,
) -> RiserSolution:
    r"""Solve steady fully developed gas–solid upflow in a vertical pipe (Sinclair & Jackson 1989).

    Model, boundary conditions and discretisation: see :mod:`jaxbc._src.solvers.riser`.
    Differentiable with respect to every array field of `flow`, `gas`, `material` and
    `wall` by implicit differentiation of the converged discrete equations; jit-/vmap-able.

    Parameters
    ----------
    flow : RiserFlow
        Radius, solids flux and exactly one of `pressure_gradient` (mode (a)) or
        `gas_flux` (mode (b)).
    gas : Gas
        Gas density, laminar viscosity, drag law, fluctuation damping.
    material : Material
        Particle restitution, diameter (`d_p <= R/10`), density, packing limit, `g0`.
    wall : Wall
        The Johnson–Jackson wall (constant `phi` or `phi` from `mu`, `e_w`, `method`,
        `law`, `spin`), as for :func:`~jaxbc._src.solvers.couette.solve_couette`.
    n_cells : int
        Number of uniform radial cells, even, `>= 4` (static).
    tol : float, optional
        Newton tolerance on the residual rows, each relative to the magnitude of its terms:
        converged when every row lies within `tol` of its own rounding-error bound (which
        grows on fine grids, see the module); default `1e-12` in float64, `1e-4` in float32.
    max_iter : int
        Newton iteration limit (accepted and rejected steps).
    throw : bool
        Raise :class:`RiserConvergenceError` when the solve fails: eagerly, and under
        `jit`, `vmap` or `grad` from a runtime check in the compiled program (a
        `jax.errors.JaxRuntimeError` carrying its message).
    initial : RiserSolution, optional
        Start Newton from this solution (continuation, or the choice of a branch), on the same
        or another grid (interpolated). Default: the homogeneous guess in mode (b) up to 128
        cells, else grid sequencing from 16 cells, refining by at most 8 per level, each level
        started from the previous one; mode (a) begins with a mode-(b) solve (see the
        module). A non-finite `initial` falls back on the homogeneous guess. A direct start
        that fails in an eager call is retried once from the 16-cell solution.

    Returns
    -------
    RiserSolution
        Profiles, wall values, `dp/dz`, mass fluxes and the Newton outcome (NaN profiles when
        not converged).

    Raises
    ------
    ValueError
        For concrete out-of-range parameters (naming the parameter and its range), a flow
        with both or neither of `pressure_gradient` and `gas_flux`, a bad `n_cells`.
    RiserConvergenceError
        With `throw=True` when the Newton solve fails (under `jit`/`vmap` when the program
        runs, as a `jax.errors.JaxRuntimeError` carrying its message).
    """
    return solve(_Riser, (flow, gas, material, wall, initial), n_cells=n_cells, tol=tol,
                 max_iter=max_iter, throw=throw)  # fmt: skip


#: The documented range that converges from the default start (docs/riser.md, measured on the
#: case R = 15 mm, d_p = 150 um, W_s = 20, W_g = 6, phi = 0.1, 16 and 100 cells), for the
#: failure message; beyond it, continue with `initial=` from a converged solution
_RANGE = (
    "From the default start the riser converges, one parameter at a time about the documented "
    "case (R = 15 mm, W_s = 20, W_g = 6 kg/m^2/s), for 4 <= W_g <= 6 kg/m^2/s, "
    "0.5 <= W_s <= 20 kg/m^2/s and radius <= 0.03 m; beyond, start from a converged "
    "solution with initial= and continue in steps (W_g = 3 was reached from 4 in steps of "
    "10%)."
)


class _Riser(Problem):
    """The riser scene for the driver: inputs `(flow, gas, material, wall, initial)`, in
    units of `R`, `rho_p` and `U = sqrt(g R)` (see the module); `initial` (a solution or
    `None`) is the start, from :func:`_sequence` by default (:meth:`prepare`)."""

    name = "riser"
    solution = RiserSolution
    error = RiserConvergenceError
    grid_fields = ("r",)
    compile_options = FUSION_OFF_OPTIONS
    failure_hint = _RANGE

    def __init__(self, inputs, n_cells):
        super().__init__(inputs, n_cells)
        self.flow, self.gas, self.material, self.wall, self.start = inputs
        self.fun, self.solver, consts = _equations(self.flow, self.gas, self.material,
                                                   self.wall, n_cells)  # fmt: skip
        self.mat, self.ug, self.U, self.stress, self.ws, self.wg, self.dpdz, self.bound = consts

    @classmethod
    def check(cls, inputs, n_cells, tol, max_iter):
        flow, gas, material, wall, _ = inputs
        return _check_inputs(flow, gas, material, wall, n_cells, tol, max_iter)

    @classmethod
    def dtype(cls, inputs):
        # the start does not set the dtype (it is cast to that of the parameters)
        return jnp.result_type(*jax.tree_util.tree_leaves(inputs[:4]), float)

    @classmethod
    def prepare(cls, inputs, n_cells, max_iter):
        flow, gas, material, wall, initial = inputs
        if initial is not None and not isinstance(initial, RiserSolution):
            raise ValueError(f"initial must be a RiserSolution or None; got {initial!r}.")
        if initial is None:
            initial = _sequence(flow, gas, material, wall, n_cells, max_iter)
        return flow, gas, material, wall, initial

    @classmethod
    def retry(cls, inputs, n_cells, max_iter):
        # a direct start that failed is retried from the coarse grid's solution: mode (b)
        # on <= 128 cells starts directly to save a compiled program, and Newton can stall
        # from the homogeneous guess (100 cells, mu = 0.2 did)
        flow, gas, material, wall, initial = inputs
        if initial is not None or _levels(int(n_cells), flow.mode)[:-1] or n_cells <= _COARSE:
            return None
        frozen = jax.lax.stop_gradient((flow, gas, material, wall))
        start = solve_riser(*frozen, n_cells=_COARSE, max_iter=max_iter, throw=False)
        return flow, gas, material, wall, start

    def initial(self):
        n, mode = self.n_cells, self.flow.mode
        x0 = _initial_guess(n, self.mat, self.ug, self.ws, self.wg, self.dpdz, mode)
        if self.start is not None:
            # a failed (NaN) previous solve, e.g. a coarse level of the grid sequence, falls
            # back on the default guess
            x1 = _from_solution(self.start, self.flow, self.material, self.U, self.stress,
                                mode, n)  # fmt: skip
            finite = jnp.all(
                jnp.stack([jnp.all(jnp.isfinite(a)) for a in jax.tree_util.tree_leaves(x1)])
            )
            x0 = jax.tree_util.tree_map(lambda a, b: jnp.where(finite, a, b), x1, x0)
        return x0

    def residual(self, xp):
        return self.fun(xp)[0]

    def residual_with_aux(self, xp):
        return self.fun(xp)

    def noise(self, xp, f):
        return self.bound(xp, f)

    def linear_solver(self):
        return self.solver

    def step_size(self, dxp):
        return _step_size(dxp)

    def outputs(self, xp):
        return _dimensional(xp, self.flow, self.gas, self.material, self.wall)


_COARSE = 16  # the grid every default start begins on (Newton converges there from the guess)
_RATIO = 8  # largest refinement between two levels of the grid sequence


_DIRECT = 128  # mode (b) up to this grid starts from the homogeneous guess (no coarse level)


def _levels(n: int, mode: str) -> list[int]:
    """Grids of the sequence ending at `n`: `16`, then refinements by at most 8 (even sizes).

    Mode (b) on at most 128 cells is solved directly (from the homogeneous guess Newton
    converged there for every documented case; a coarse level would cost another compiled
    program per configuration).
    """
    if mode == "fluxes" and n <= _DIRECT:
        return [n]
    levels = [n]
    while levels[-1] > _RATIO * _COARSE:
        levels.append(2 * math.ceil(levels[-1] / (2 * _RATIO)))
    return [_COARSE, *levels[::-1]] if n > _COARSE else levels[::-1]


def _sequence(flow, gas, material, wall, n, max_iter):
    """The default start of a solve on `n` cells: solutions on coarser grids (`None` when
    `n` is the coarsest grid of mode (b)), each started from the previous one.

    Mode (a) (`dp/dz` given) begins with a mode-(b) solve on the coarsest grid, at the gas flux
    of a superficial velocity of 5 terminal velocities (or the homogeneous flow's, if larger),
    and a mode-(a) solve there started from it: from the homogeneous guess Newton finds no
    flow or another steady state. No derivatives flow through these solves (they only make
    the start).
    """
    levels = _levels(n, flow.mode)[:-1]
    if flow.mode == "fluxes" and not levels:
        return None
    flow, gas, material, wall = jax.lax.stop_gradient((flow, gas, material, wall))
    args = dict(max_iter=max_iter, throw=False)
    prev = None
    if flow.mode == "pressure":
        probe = dataclasses.replace(
            flow, pressure_gradient=None, gas_flux=_probe_gas_flux(flow, gas, material)
        )
        prev = solve_riser(probe, gas, material, wall, n_cells=_COARSE, **args)
        levels = levels or [_COARSE]
        if n == _COARSE:
            return prev
    for m in levels:
        prev = solve_riser(flow, gas, material, wall, n_cells=m, initial=prev, **args)
    return prev


@jax.jit
def _probe_gas_flux(flow, gas, material):
    """A gas flux that carries the solids (the start of mode (a), :func:`_sequence`)."""
    mat, ug, U, _ = _units(flow, gas, material)
    ws = flow.solids_flux / (material.rho_p * U)
    dpdz = flow.pressure_gradient / (material.rho_p * flow.gravity)
    dtype = jnp.result_type(ws, float)
    buoy = lambda a: _buoyant_weight(a, ug)  # noqa: E731
    drag = lambda a, dv: _drag_force(a, dv, ug, mat)  # noqa: E731
    big = jnp.asarray(1e3, dtype)
    # terminal velocity of one particle, and the homogeneous flow at the given dp/dz
    a_t = jnp.asarray(1e-7, dtype)
    v_t = _bisect(lambda dv: drag(a_t, dv) - buoy(a_t), jnp.zeros((), dtype), big)
    a0 = jnp.clip((-dpdz - ug.rho) / (1.0 - ug.rho), 1e-7, 0.5 * mat.alpha_max)
    dv0 = _bisect(lambda dv: drag(a0, dv) - buoy(a0), jnp.zeros((), dtype), big)
    u_hom = (1.0 - a0) * (ws / a0 + dv0)
    return jnp.maximum(u_hom, 5.0 * v_t) * ug.rho * material.rho_p * U


def riser_budgets(
    solution: RiserSolution, flow: RiserFlow, gas: Gas, material: Material, wall: Wall
) -> dict:
    r"""Integral balances of the discrete solution, per radian and unit length (SI).

    Evaluated from the returned profiles with the same face fluxes as the solver:

    * axial momentum: `pressure_force = R^2/2 (-dp/dz)`, `weight = sum r_i h (eps rho_g +
      alpha rho_p) g`, `wall_shear = R (tau_g,w + S)`; `momentum_imbalance =
      pressure_force - weight - wall_shear`;
    * granular energy: `shear_production` (discrete, telescoping), `wall_flux = R (v_s(R)
      S - D)` (net, into the flow), `wall_slip_work = R v_s(R) S`, `wall_dissipation = R D`,
      `collisional_dissipation = sum r_i h gamma_i`, `drag_dissipation = sum r_i h 3 beta
      Theta` and `energy_imbalance = production + wall_flux - collisional - drag`.

    Both imbalances vanish to the solver tolerance (relative to the largest term). For a
    channel (`geometry="channel"`, half-width `a`): per unit depth of one half of the gap,
    `pressure_force = a (-dp/dz)`, `wall_shear = tau_g,w + S`, `r_f = 1`, volumes `h`.

    Parameters
    ----------
    solution : RiserSolution
        One converged solve (not a batch: under `vmap` call this inside the `vmap`), from
        :func:`solve_riser` with the same `flow`, `gas`, `material` and `wall`; a
        non-converged (NaN) solution gives NaN budgets.
    flow : RiserFlow
        Radius and gravity (`pressure_gradient`/`gas_flux` are read from `solution`).
    gas : Gas
        Gas density, viscosity, drag law and `damping` (`drag_dissipation` is 0 without).
    material : Material
        As for the solve (closures of Lun et al. 1984 and `rho_p`).
    wall : Wall
        As for the solve; only `e_w` enters (the wall dissipation `D`; `S` is read from
        `solution`).

    Returns
    -------
    dict of str to jax.Array
        Scalars (shape `()`), per radian and per metre of pipe: `pressure_force`,
        `weight`, `wall_shear`, `momentum_imbalance` in N/m; `shear_production`,
        `wall_flux`, `wall_slip_work`, `wall_dissipation`, `collisional_dissipation`,
        `drag_dissipation`, `energy_imbalance` in W/m.

    Raises
    ------
    ValueError
        From the closures and wall terms for concrete out-of-range inputs (e.g. `e_w`
        outside `[0, 1]`, `rho_p <= 0`, Bagnold `alpha_max` outside `(0, 1]`), naming
        the parameter; traced: NaN. Nothing else is checked: use the arguments of the solve.
    """
    R, g, rho_p = flow.length, flow.gravity, material.rho_p
    n = solution.r.shape[-1]
    h = R / n
    rc = solution.r
    # a channel per unit depth: unit face areas and a unit length unit in the wall terms
    rf = jnp.ones(n + 1) if flow.channel else jnp.arange(n + 1) * h
    vol = h * jnp.ones_like(rc) if flow.channel else rc * h
    per = 1.0 if flow.channel else R
    eps = 1.0 - solution.alpha
    mu_s = shear_viscosity(solution.alpha, solution.theta, material)
    mu_s_w = shear_viscosity(solution.alpha_wall, solution.theta_wall, material)
    vs, vw = solution.solids_velocity, solution.slip
    grad_w = (8.0 * vw - 9.0 * vs[-1] + vs[-2]) / (3.0 * h)
    tau = jnp.concatenate(
        [jnp.zeros(1), 0.5 * (mu_s[1:] + mu_s[:-1]) * jnp.diff(vs) / h, (mu_s_w * grad_w)[None]]
    )
    vf = jnp.concatenate([vs[:1], 0.5 * (vs[1:] + vs[:-1]), vw[None]])
    prod = jnp.sum(rf[1:] * tau[1:] * (vf[1:] - vs) + rf[:-1] * tau[:-1] * (vs - vf[:-1]))
    s = solution.solids_wall_shear_stress
    d = wall_dissipations((wall,), solution.theta_wall[..., None], solution.alpha_wall[..., None],
                          material)[..., 0]  # fmt: skip
    beta = drag_coefficient(
        solution.alpha, solution.gas_velocity - vs, gas, material,
        slip_floor=1e-12 * jnp.sqrt(g * R),
    )  # fmt: skip
    gamma = jnp.sum(vol * dissipation_rate(solution.alpha, solution.theta, material))
    damp = jnp.sum(vol * 3.0 * beta * solution.theta) if gas.damping else 0.0 * gamma
    pressure_force = (R if flow.channel else 0.5 * R**2) * -solution.pressure_gradient
    weight = jnp.sum(vol * (eps * gas.rho + solution.alpha * rho_p)) * g
    wall_shear = per * (solution.gas_wall_shear_stress + s)
    wall_flux = per * (vw * s - d)
    return dict(
        pressure_force=pressure_force,
        weight=weight,
        wall_shear=wall_shear,
        momentum_imbalance=pressure_force - weight - wall_shear,
        shear_production=prod,
        wall_flux=wall_flux,
        wall_slip_work=per * vw * s,
        wall_dissipation=per * d,
        collisional_dissipation=gamma,
        drag_dissipation=damp,
        energy_imbalance=prod + wall_flux - gamma - damp,
    )
