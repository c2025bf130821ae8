r"""The paper's figures (Li & Benyahia 2012, Fig. 2–9 and A1), drawn with matplotlib.

Every `fig*` function computes its curves with the library (collision laws, exact/quadrature
`phi'`, Eq. 42–44, the stress ratio) and returns a :class:`matplotlib.figure.Figure` drawn on
an Agg canvas: no pyplot, no global matplotlib state, and matplotlib is imported only when a
figure is drawn (`import jaxbc` does not import it). :func:`write_all` writes them as PNG
(`python -m jaxbc figures --png DIR`).

Curves of the Wu et al. law and of the full kinematics use `method="quadrature"`
(:mod:`jaxbc.quadrature`); if that module is missing, those curves are left out and the panel
says so. Numbers follow the dtype JAX gives NumPy float64 input: float32 unless the caller
enabled x64 (the CLI and the notebooks do).

The paper does not list every parameter of Fig. 4–5; the defaults below are stated in each
docstring (Fig. 3's `mu = 0.35`, `e_w = 1`, `c_n = 0.5` m/s for Fig. 4; Dong and Moys'
44.5 mm ball with 80 rad/s spin for Fig. 5, with an assumed speed and friction).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

__all__ = [
    "FIGURES",
    "fig2_impulse_ratio",
    "fig3_rebound_patch_velocity",
    "fig4_tangential_restitution",
    "fig5_tangential_restitution_spin",
    "fig6_effective_specularity",
    "fig7_phi0_vs_k",
    "fig8_eq43_vs_exact",
    "fig9_stress_ratio",
    "figA1_series_vs_exact",
    "fig_kinematics",
    "phi_prime_curves",
    "write_all",
]

_SQRT_6PI = math.sqrt(6.0 * math.pi)
#: Fig. 6 and Fig. 9 cases: (a) e_w = 0.9 with these mu; (b) mu = 0.3 with these e_w.
FIG6_MU = (0.1, 0.2, 0.3, 0.4)
FIG6_E_N = (0.5, 0.7, 0.9, 1.0)
_CHUNK = 512


# --------------------------------------------------------------------------------------------
# helpers


def _figure(ncols: int = 1, nrows: int = 1, width: float = 5.2, height: float = 4.0):
    """A Figure on an Agg canvas (no pyplot) and its axes (always a flat list)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width * ncols, height * nrows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel().tolist()
    return fig, axes


def _note(ax, text: str) -> None:
    ax.text(0.02, 0.02, text, transform=ax.transAxes, fontsize=7, color="0.35", va="bottom")


def phi_prime_curves(r, k, *, law: str = "rigid", kinematics: str = "planar", method=None):
    """`phi'` on the grid `k[:, None] x r[None, :]` in one library call (NumPy array).

    Parameters
    ----------
    r, k : array_like
        1-D arrays of normalised slip and `k = (7/2) mu (1 + e_w)`.
    law : {"rigid", "wu"}
        Collision law (Eq. 15–19 or Eq. 21–23).
    kinematics : {"planar", "full"}
        With or without the planar step of Eq. 40.
    method : str, optional
        Default `"exact"` for rigid/planar, else `"quadrature"`.

    Returns
    -------
    numpy.ndarray
        Shape `(len(k), len(r))`.
    """
    from jaxbc import effective_specularity

    if method is None:
        method = "exact" if (law, kinematics) == ("rigid", "planar") else "quadrature"
    rr, kk = np.broadcast_arrays(
        np.asarray(r, np.float64)[None, :], np.asarray(k, np.float64)[:, None]
    )
    # fixed-size chunks: every figure reuses one compiled program per method (compilation,
    # not evaluation, dominates the cost of a figure)
    flat_r, flat_k = rr.ravel(), kk.ravel()
    n = flat_r.size
    pad = -n % _CHUNK
    flat_r = np.concatenate([flat_r, np.zeros(pad)])
    flat_k = np.concatenate([flat_k, np.full(pad, flat_k[0])])  # a k inside every method's range
    out = [
        np.asarray(
            effective_specularity(
                flat_r[i : i + _CHUNK],
                flat_k[i : i + _CHUNK],
                law=law,
                kinematics=kinematics,
                method=method,
            ),
            np.float64,
        )
        for i in range(0, flat_r.size, _CHUNK)
    ]
    return np.concatenate(out)[:n].reshape(rr.shape)


@functools.lru_cache(maxsize=8)
def _fig6_data(n_r: int):
    from jaxbc.collision import k_parameter

    r = np.geomspace(1e-2, 1e2, n_r)
    cases = [("a", mu, 0.9) for mu in FIG6_MU] + [("b", 0.3, e) for e in FIG6_E_N]
    k = np.array([float(k_parameter(mu, e)) for _, mu, e in cases])
    rigid = phi_prime_curves(r, k)
    wu = phi_prime_curves(r, k, law="wu")
    return r, cases, k, rigid, wu


def _colors(n: int):
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(0.1 + 0.75 * i / max(n - 1, 1)) for i in range(n)]


# --------------------------------------------------------------------------------------------
# single collisions (Fig. 2–5)


def fig2_impulse_ratio(psi_max: float = 10.0):
    """Fig. 2: impulse ratio `f/mu` against `psi` (Wu et al. Eq. 21, rigid body Eq. 15–19).

    Parameters
    ----------
    psi_max : float
        Upper end of the `psi` axis.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from jaxbc.collision import RigidBody, WuEtAl

    psi = np.linspace(0.0, psi_max, 801)
    wu, rb = WuEtAl(0.35, 1.0), RigidBody(0.35, 1.0)
    fig, (ax,) = _figure()
    ax.plot(psi, np.asarray(wu.g(psi)), label="Wu et al., Eq. 21 ($\\nu$ = 0.3)")
    ax.plot(psi, np.asarray(rb.g(psi)), "--", label="rigid body, $\\min(\\psi/7, 1)$")
    pc = float(wu.psi_crit)
    ax.axvline(pc, color="0.6", lw=0.8, ls=":")
    ax.annotate(
        f"$\\psi_{{crit}}$ = {pc:.3f}", (pc, 0.3), xytext=(5, 0), textcoords="offset points"
    )
    ax.set(xlabel="normalised impact angle $\\psi$", ylabel="$f/\\mu$", xlim=(0, psi_max))
    ax.set_ylim(0, 1.1)
    ax.set_title("Fig. 2: impulse ratio")
    ax.legend(loc="lower right")
    return fig


def fig3_rebound_patch_velocity(psi_max: float = 15.0):
    """Fig. 3: rebound contact-patch velocity `Psi_cr` against `psi` (Eq. 25).

    `Psi_cr = psi - 7 sign(psi) f/mu` is odd in `psi` (initial spin gives `psi < 0`). The
    relation depends on `psi` only; the caption's `c_n = 0.5` m/s, `mu = 0.35`,
    `e_w = 1` fix the physical scales of the DEM data, not the curve.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from jaxbc.collision import RigidBody, WuEtAl

    psi = np.linspace(-psi_max, psi_max, 1201)
    fig, (ax,) = _figure()
    for law, label, ls in (
        (WuEtAl(0.35, 1.0), "Wu et al., Eq. 25 with Eq. 21", "-"),
        (RigidBody(0.35, 1.0), "rigid body", "--"),
    ):
        ax.plot(psi, np.asarray(law.rebound_patch_velocity(psi)), ls, label=label)
    ax.axhline(0, color="0.8", lw=0.6)
    ax.axvline(0, color="0.8", lw=0.6)
    ax.set(xlabel="$\\psi$", ylabel="$\\Psi_{cr}$", xlim=(-psi_max, psi_max))
    ax.set_title("Fig. 3: rebound tangential velocity of the contact patch")
    ax.legend(loc="upper left")
    return fig


def _transition_angles(law, c_n, spin):
    """Impact angles (deg from the normal, fixed `c_n`) where `|psi|` crosses saturation."""
    sat = float(getattr(law, "psi_crit", 7.0))
    out = []
    for sgn in (1.0, -1.0):
        c_t = spin + sgn * sat * float(law.k) * c_n / 7.0
        if c_t > 0:
            out.append(math.degrees(math.atan(c_t / c_n)))
    return out


def fig4_tangential_restitution(
    mu: float = 0.35,
    e_w: float = 1.0,
    c_n: float = 0.5,
    spins: Sequence[float] = (-0.5, -0.25, 0.25, 0.5),
):
    r"""Fig. 4: tangential restitution `e_t` against the impact angle, (a) without and (b) with
    initial spin (rigid body Eq. 20, Wu et al. Eq. 24).

    `theta_i` is measured from the wall normal, `tan(theta_i) = c_t / c_n`, at fixed
    `c_n`; vertical lines mark the sliding/non-sliding transition (`|psi| = 7` rigid,
    `psi_crit` Wu).

    Parameters
    ----------
    mu, e_w : float
        Friction and normal restitution (default: Fig. 3's values).
    c_n : float
        Normal impact speed (m/s).
    spins : sequence of float
        Initial `R omega` (m/s) for panel (b); positive reduces the contact-point velocity
        `c~_t = c_t - R omega` (Eq. 7).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from jaxbc.collision import RigidBody, WuEtAl

    theta = np.linspace(0.5, 89.5, 713)
    c_t = c_n * np.tan(np.radians(theta))
    laws = (
        (RigidBody(mu, e_w), "rigid body, Eq. 20", "--"),
        (WuEtAl(mu, e_w), "Wu et al., Eq. 24", "-"),
    )
    fig, (a, b) = _figure(2)
    for law, label, ls in laws:
        a.plot(
            theta,
            np.asarray(law.tangential_restitution(c_n, c_t)),
            ls,
            label=label,
            color="k" if ls == "-" else "C3",
        )
        for th in _transition_angles(law, c_n, 0.0):
            a.axvline(th, color="0.6", lw=0.7, ls=ls)
    for spin, color in zip(spins, _colors(len(spins)), strict=True):
        for law, label, ls in laws:
            e_t = np.asarray(law.tangential_restitution(c_n, c_t, spin))
            b.plot(
                theta,
                e_t,
                ls,
                color=color,
                label=f"{label.split(',')[0]}, R$\\omega$ = {spin:+g} m/s",
            )
            for th in _transition_angles(law, c_n, spin):
                b.axvline(th, color=color, lw=0.6, ls=":")
    a.set_title(f"Fig. 4(a): no initial spin ($\\mu$ = {mu}, $e_w$ = {e_w})")
    b.set_title(f"Fig. 4(b): initial spin ($c_n$ = {c_n} m/s)")
    for ax in (a, b):
        ax.set(
            xlabel="impact angle $\\theta_i$ from the normal (deg)", ylabel="$e_t$", xlim=(0, 90)
        )
        ax.axhline(0, color="0.85", lw=0.6)
    a.set_ylim(0.0, 1.05)
    b.set_ylim(-1.5, 2.5)
    a.legend(loc="lower right")
    b.legend(fontsize=6.5, ncol=2, loc="upper right")
    return fig


def fig5_tangential_restitution_spin(
    speed: float = 2.5,
    omega: float = 80.0,
    d_p: float = 0.0445,
    mu: float = 0.1,
    e_w: float = 0.8,
):
    r"""Fig. 5: `e_t` against the impact angle with an initial spin of 80 rad/s, (a) forward,
    (b) backward (Eq. 20 and 24; Dong and Moys' 44.5 mm steel ball).

    The paper gives the ball and the spin; the impact `speed`, `mu` and `e_w` here are
    assumed values of a steel–steel impact. Forward spin raises the contact-point velocity
    (`R omega = -d_p omega / 2` in the convention of Eq. 7): the ball slides throughout and
    both laws coincide; backward spin (`+d_p omega / 2`) hinders sliding.

    Parameters
    ----------
    speed : float
        Impact speed `|c_i|` (m/s); `c_n = speed cos(theta_i)`, `c_t = speed sin(theta_i)`.
    omega, d_p : float
        Spin (rad/s) and ball diameter (m).
    mu, e_w : float
        Friction and normal restitution.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from jaxbc.collision import RigidBody, WuEtAl

    theta = np.linspace(3.0, 87.0, 673)
    c_n = speed * np.cos(np.radians(theta))
    c_t = speed * np.sin(np.radians(theta))
    r_omega = 0.5 * d_p * omega
    fig, axes = _figure(2)
    for ax, spin, name in ((axes[0], -r_omega, "forward"), (axes[1], r_omega, "backward")):
        for law, label, ls, color in (
            (WuEtAl(mu, e_w), "Wu et al., Eq. 24", "-", "k"),
            (RigidBody(mu, e_w), "rigid body, Eq. 20", "--", "C3"),
        ):
            e_t = np.asarray(law.tangential_restitution(c_n, c_t, spin))
            ax.plot(theta, e_t, ls, color=color, label=label)
        ax.axhline(0, color="0.85", lw=0.6)
        ax.axhline(1, color="0.85", lw=0.6)
        ax.set(xlabel="impact angle $\\theta_i$ from the normal (deg)", ylabel="$e_t$")
        ax.set_title(f"Fig. 5({'ab'[name == 'backward']}): {name} spin {omega:g} rad/s")
        ax.legend(loc="best")
    axes[0].set_ylim(-3, 1.2)
    axes[1].set_ylim(0, 4)
    _note(axes[1], f"|c| = {speed} m/s, $\\mu$ = {mu}, $e_w$ = {e_w} (assumed), d = {d_p} m")
    return fig


# --------------------------------------------------------------------------------------------
# effective specularity (Fig. 6–8, A1, kinematics)


def _fig6_panels(cases, axes):
    """Fig. 6/9 panels: `(panel, ax, [(case index, colour, mu, e_w, label), ...])`."""
    for panel, ax in zip("ab", axes, strict=True):
        idx = [i for i, c in enumerate(cases) if c[0] == panel]
        rows = []
        for i, color in zip(idx, _colors(len(idx)), strict=True):
            _, mu, e = cases[i]
            lab = f"$\\mu$ = {mu}" if panel == "a" else f"$e_w$ = {e}"
            rows.append((i, color, mu, e, lab))
        yield panel, ax, rows


def fig6_effective_specularity(n_r: int = 120):
    r"""Fig. 6: `phi'` against `r`: (a) `e_w = 0.9`, `mu = 0.1 .. 0.4`; (b) `mu = 0.3`,
    `e_w = 0.5 .. 1`; rigid body (exact) and Wu et al. (quadrature), with the all-sliding
    `2k / (7 sqrt(6 pi) r)` and no-sliding `1/7` limits (docs/model.md).

    Parameters
    ----------
    n_r : int
        Points in `r` (log-spaced on `[1e-2, 1e2]`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    r, cases, k, rigid, wu = _fig6_data(n_r)
    fig, axes = _figure(2)
    for panel, ax, cases_in_panel in _fig6_panels(cases, axes):
        for i, color, _, _, lab in cases_in_panel:
            ax.loglog(r, rigid[i], "-", color=color, label=f"{lab} (k = {k[i]:.3g})")
            ax.loglog(r, wu[i], "--", color=color)
            slide = 2 * k[i] / (7 * _SQRT_6PI * r)
            ax.loglog(r, np.where(slide < 0.2, slide, np.nan), ":", color=color, lw=0.9)
        ax.axhline(1 / 7, color="k", ls="-.", lw=0.9)
        ax.set(xlabel="$r = u/\\sqrt{3\\Theta}$", ylabel="$\\phi'$", ylim=(1e-3, 0.2))
        ax.set_title("Fig. 6(a): $e_w$ = 0.9" if panel == "a" else "Fig. 6(b): $\\mu$ = 0.3")
        ax.legend(loc="lower left", fontsize=7)
        _note_lines(ax)
    return fig


def _note_lines(ax) -> None:
    text = (
        "solid: rigid body (exact); dashed: Wu et al. (quadrature)\n"
        "dotted: all sliding; dash-dot: no sliding 1/7"
    )
    ax.text(
        0.98, 0.62, text, transform=ax.transAxes, fontsize=6.5, ha="right", va="top", color="0.3"
    )


def fig7_phi0_vs_k(r_values: Sequence[float] = (0.01, 0.001, 0.0001), k_max: float = 10.0):
    """Fig. 7: `phi'` against `k` at small `r` (rigid body), which collapse onto
    `phi'_0(k) = 2 atan(k) / (7 pi)`; with Eq. 44 for comparison.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from jaxbc.correlations import phi0_eq44

    k = np.linspace(1e-3, k_max, 400)
    phi = phi_prime_curves(np.asarray(r_values), k).T
    fig, (ax,) = _figure()
    for row, rv, ls in zip(phi, r_values, ("-", "--", ":"), strict=False):
        ax.plot(k, row, ls, lw=2 if ls == "-" else 1.2, label=f"exact, r = {rv:g}")
    ax.plot(k, 2 * np.arctan(k) / (7 * np.pi), color="0.5", lw=0.8, label="$2\\arctan(k)/(7\\pi)$")
    ax.plot(
        k, np.asarray(phi0_eq44(k, small_k_linear=False)), "-.", color="C3", lw=1, label="Eq. 44"
    )
    ax.axhline(1 / 7, color="k", lw=0.6, ls=":")
    ax.set(xlabel="k", ylabel="$\\phi'$", xlim=(0, k_max), ylim=(0, 0.16))
    ax.set_title("Fig. 7: $\\phi'$ against k at small r (rigid body)")
    ax.legend(loc="lower right")
    return fig


def _approximation_vs_exact(method, label, title, ks, r, ylim=None):
    """Two panels: `phi'` by `method` (dashed) and exact (solid); its relative error."""
    exact = phi_prime_curves(r, ks)
    approx = phi_prime_curves(r, ks, method=method)
    fig, (a, b) = _figure(2)
    for i, color in enumerate(_colors(len(ks))):
        a.loglog(r, exact[i], "-", color=color, label=f"k = {ks[i]:g}")
        a.loglog(r, approx[i], "--", color=color)
        b.semilogx(r, approx[i] / exact[i] - 1, color=color, label=f"k = {ks[i]:g}")
    a.set(xlabel="r", ylabel="$\\phi'$")
    if ylim is not None:
        a.set(ylim=ylim)
    a.set_title(f"{title}: {label} (dashed) vs exact (solid)")
    b.set(xlabel="r", ylabel=f"{label} / exact $-$ 1")
    b.axhline(0, color="0.8", lw=0.6)
    b.set_title(f"relative error of {label}")
    a.legend(loc="lower left", fontsize=7)
    b.legend(loc="best", fontsize=7)
    return fig


def fig8_eq43_vs_exact(ks: Sequence[float] = (0.1, 0.5, 1.0, 2.0, 5.0, 10.0), n_r: int = 200):
    """Fig. 8: Eq. 43 (with Eq. 44, as MFiX) against the exact rigid-body `phi'` for several
    `k`; (b) its relative error (the jump in curvature where the branches meet).

    Returns
    -------
    matplotlib.figure.Figure
    """
    r = np.geomspace(1e-3, 1e2, n_r)
    return _approximation_vs_exact("fit", "Eq. 43–44", "Fig. 8", ks, r, ylim=(1e-3, 0.2))


def figA1_series_vs_exact(ks: Sequence[float] = (0.1, 0.5, 0.8, 0.95), n_r: int = 200):
    """Fig. A1: the series Eq. A5 (= Eq. 42) against the exact `phi'` for `k = 0.1, 0.5,
    0.8, 0.95`; (b) its relative error, growing with `k` in the non-sliding range.

    Returns
    -------
    matplotlib.figure.Figure
    """
    r = np.geomspace(1e-2, 1e2, n_r)
    return _approximation_vs_exact("series", "Eq. A5", "Fig. A1", ks, r)


def fig_kinematics(ks: Sequence[float] = (0.1, 0.5, 2.0, 10.0), n_r: int = 100):
    r"""Planar step of Eq. 40 against the full kinematics: (a) `phi'` of both (rigid body);
    (b) `phi'_planar / phi'_full - 1` for the rigid body and Wu et al. (docs/model.md: 27% as
    `k -> 0`, 21% at `k = 0.5` for small `r`, about 2% at `r = 3`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (a, b) = _figure(2)
    r = np.concatenate([[0.0], np.geomspace(1e-2, 1e2, n_r)])
    planar = phi_prime_curves(r, ks)
    full = phi_prime_curves(r, ks, kinematics="full")
    wu_p = phi_prime_curves(r, ks, law="wu")
    wu_f = phi_prime_curves(r, ks, law="wu", kinematics="full")
    rr = r[1:]
    for i, color in enumerate(_colors(len(ks))):
        a.loglog(rr, planar[i, 1:], "-", color=color, label=f"k = {ks[i]:g}")
        a.loglog(rr, full[i, 1:], "--", color=color)
        b.semilogx(rr, planar[i, 1:] / full[i, 1:] - 1, "-", color=color, label=f"k = {ks[i]:g}")
        b.semilogx(rr, wu_p[i, 1:] / wu_f[i, 1:] - 1, ":", color=color)
    a.set(xlabel="r", ylabel="$\\phi'$", ylim=(1e-3, 0.2))
    a.set_title("rigid body: planar step (solid) vs full kinematics (dashed)")
    b.set(xlabel="r", ylabel="$\\phi'_{planar} / \\phi'_{full} - 1$")
    b.set_title("overstatement by the planar step (dotted: Wu et al.)")
    b.axhline(0, color="0.8", lw=0.6)
    a.legend(loc="lower left", fontsize=7)
    b.legend(loc="upper right", fontsize=7)
    return fig


# --------------------------------------------------------------------------------------------
# stress ratio (Fig. 9)


def fig9_stress_ratio(n_r: int = 120, beta0: float = 0.0):
    r"""Fig. 9: `R = (7/2) (1+e_w)/(1+beta_0) S/N` against `r` for the cases of Fig. 6
    ((a) `e_w = 0.9`, (b) `mu = 0.3`), both laws, with Jenkins' limits: all sliding
    `S/N = mu` (Eq. 47, `R = k`) and no sliding `S/N = (3/7)(1+beta_0)/(1+e_w) r`
    (Eq. 48, `R = 3r/2`). Louge's particle-simulation data are not reproduced.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from jaxbc.boundary import (
        jenkins_no_sliding_ratio,
        jenkins_sliding_ratio,
        normalised_stress_ratio,
    )

    r, cases, k, rigid, wu = _fig6_data(n_r)
    fig, axes = _figure(2)
    for panel, ax, cases_in_panel in _fig6_panels(cases, axes):
        for i, color, mu, e, lab in cases_in_panel:
            scale = 3.5 * (1 + e) / (1 + beta0)
            ax.loglog(
                r,
                np.asarray(normalised_stress_ratio(r, rigid[i], e, beta0)),
                "-",
                color=color,
                label=lab,
            )
            ax.loglog(r, np.asarray(normalised_stress_ratio(r, wu[i], e, beta0)), "--", color=color)
            ax.axhline(scale * float(jenkins_sliding_ratio(mu)), color=color, ls=":", lw=0.9)
        e0 = cases_in_panel[0][3]
        jn = 3.5 * (1 + e0) / (1 + beta0) * np.asarray(jenkins_no_sliding_ratio(r, e0, beta0))
        ax.loglog(r, np.where(jn < 20, jn, np.nan), "k-.", lw=0.9, label="Jenkins, no sliding")
        ax.set(xlabel="r", ylabel="R", ylim=(1e-2, 10))
        ax.set_title(
            "Fig. 9(a): $e_w$ = 0.9, $\\beta_0$ = 0"
            if panel == "a"
            else "Fig. 9(b): $\\mu$ = 0.3, $\\beta_0$ = 0"
        )
        ax.legend(loc="lower right", fontsize=7)
        text = "solid: rigid body; dashed: Wu et al.; dotted: Jenkins, all sliding (R = k)"
        ax.text(0.02, 0.98, text, transform=ax.transAxes, fontsize=6.5, va="top", color="0.3")
    return fig


# --------------------------------------------------------------------------------------------

#: Figure name -> function (`python -m jaxbc figures --only NAME ...`).
FIGURES: dict[str, Callable] = {
    "fig2": fig2_impulse_ratio,
    "fig3": fig3_rebound_patch_velocity,
    "fig4": fig4_tangential_restitution,
    "fig5": fig5_tangential_restitution_spin,
    "fig6": fig6_effective_specularity,
    "fig7": fig7_phi0_vs_k,
    "fig8": fig8_eq43_vs_exact,
    "figA1": figA1_series_vs_exact,
    "kinematics": fig_kinematics,
    "fig9": fig9_stress_ratio,
}


def write_all(
    out_dir,
    only: Sequence[str] | None = None,
    progress: Callable[[str], None] | None = None,
    dpi: int = 110,
) -> list[Path]:
    """Draw the figures and write them as `<out_dir>/<name>.png`.

    Parameters
    ----------
    out_dir : path-like
        Directory (created if needed).
    only : sequence of str, optional
        Names from :data:`FIGURES` (default: all).
    progress : callable, optional
        Receives one line per figure.
    dpi : int
        Resolution.

    Returns
    -------
    list of pathlib.Path
        The files written.

    Raises
    ------
    ValueError
        For an unknown figure name.
    """
    names = list(FIGURES) if not only else list(only)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise ValueError(f"unknown figure(s) {unknown}; choose from {list(FIGURES)}.")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name in names:
        if progress is not None:
            progress(f"drawing {name}")
        fig = FIGURES[name]()
        path = out / f"{name}.png"
        fig.savefig(path, dpi=dpi)
        written.append(path)
    return written
