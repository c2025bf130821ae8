"""Numerical check of every formula stated in docs/model.md, in mpmath.

Each formula is compared with an independent evaluation (quadrature of the integral definition,
numerical differentiation, or a limit taken at extreme arguments) and the agreement is printed
as a relative difference. Nothing here imports jaxbc unless ``--with-jaxbc`` is given, which
adds a comparison of the library's exact and quadrature methods with the same mpmath values
(needs ``PYTHONPATH`` pointing at the repository).

Notation as in docs/model.md: ``v = sqrt(3) r``, ``c = 1/sqrt(1 + k^2)``, ``N`` and ``P`` the
standard normal density and distribution, ``T(h, a)`` Owen's T function.

Run: ``python scripts/check_model_formulas.py [--with-jaxbc]`` (about half a minute).
"""

from __future__ import annotations

import sys
import time

import mpmath as mp
from mpmath.calculus.quadrature import GaussLegendre

mp.mp.dps = 30
TOL = mp.mpf("1e-12")  # pass mark for identities evaluated to 30 digits
FAILURES: list[str] = []

# (r, k) points where the three forms of phi' are compared
POINTS = [("0.05", "0.3"), ("0.4", "1"), ("1", "0.1"), ("1.5", "4"), ("3", "10"), ("0.7", "50")]
# the (slow) fully numerical 2-D quadrature of the definition runs at these
POINTS_2D = [("0.05", "0.3"), ("1.5", "4"), ("0.7", "50")]


# ------------------------------------------------------------------------------------------
# helpers


def report(name, got, want, tol=TOL):
    """Print the relative difference of ``got`` and ``want``; record a failure above ``tol``."""
    got, want = mp.mpf(got), mp.mpf(want)
    scale = abs(want) if want != 0 else mp.mpf(1)
    rel = abs(got - want) / scale
    ok = rel <= tol
    if not ok:
        FAILURES.append(name)
    flag = "ok  " if ok else "FAIL"
    print(f"  {flag} {name:<62s} rel. diff {mp.nstr(rel, 3):>9s}  (tol {mp.nstr(tol, 1)})")
    return rel


def section(title):
    print(f"\n{title}")


def N(x):
    return mp.npdf(x)


def P(x):
    return mp.ncdf(x)


def owens_t(h, a):
    """Owen's T by its defining integral (Owen 1956)."""
    f = lambda x: mp.exp(-h * h * (1 + x * x) / 2) / (1 + x * x)
    return mp.quad(f, [0, a]) / (2 * mp.pi)


def erf_over_x(w):
    return 2 / mp.sqrt(mp.pi) if w == 0 else mp.erf(w) / w


# ------------------------------------------------------------------------------------------
# the three forms of phi' (rigid body, planar step)


def clip_mean(v, a):
    """E[clip(w, -a, a)], w ~ N(v, 1), in closed form (docs/model.md, Eq. 40)."""
    return -a + (v + a) * P(v + a) + N(v + a) - (v - a) * P(v - a) - N(v - a)


def clip_mean_quad(v, a):
    """E[clip(w, -a, a)] by quadrature."""
    return mp.quad(lambda w: N(w - v) * min(max(w, -a), a), [-mp.inf, -a, a, mp.inf])


def no_slide_fraction(v, k):
    """int_0^inf N(t) [P(v + kt) - P(v - kt)] dt: the weight of collisions that do not slide."""
    return mp.quad(lambda t: N(t) * (P(v + k * t) - P(v - k * t)), [0, v / k, mp.inf])


def owens_t_sinh(h, a):
    """Owen's T after x = sinh u: (1/2pi) int_0^asinh(a) exp(-h^2 cosh^2 u / 2) sech u du."""
    f = lambda u: mp.exp(-(h**2) * mp.cosh(u) ** 2 / 2) * mp.sech(u)
    return mp.quad(f, [0, mp.asinh(a)]) / (2 * mp.pi)


def d_v_phi(v, k):
    """d(v phi')/dv of the closed form, numerically."""
    return mp.diff(lambda x: x * phi_closed(x / mp.sqrt(3), k), v)


def d_owens_t(h, a):
    return mp.diff(lambda x: owens_t(x, a), h)


def phi_closed(r, k):
    """The closed form phi'(r, k), r > 0."""
    v = mp.sqrt(3) * r
    c = 1 / mp.sqrt(1 + k * k)
    bracket = k * mp.erf(v / mp.sqrt(2)) / mp.sqrt(2 * mp.pi)
    bracket -= N(c * v) * mp.erf(k * c * v / mp.sqrt(2)) / c
    return mp.mpf(2) / 7 * (2 * owens_t(c * v, k) + bracket / v)


def phi_sech(r, k):
    """phi' = 1/(7 sqrt(pi)) int_0^asinh(k) E(z cosh u) sech u du, z = v/sqrt(2(1+k^2))."""
    v = mp.sqrt(3) * r
    z = v / mp.sqrt(2 * (1 + k * k))
    f = lambda u: erf_over_x(z * mp.cosh(u)) * mp.sech(u)
    return mp.quad(f, [0, mp.asinh(k)]) / (7 * mp.sqrt(mp.pi))


def gauss_legendre(f, edges, degree=3):
    """Sum of Gauss-Legendre rules (3 * 2**(degree-1) nodes) over the panels ``edges``."""
    key = (degree, mp.mp.prec)  # nodes at the working precision
    if key not in _NODES:
        _NODES[key] = GaussLegendre(mp.mp).calc_nodes(degree, mp.mp.prec)
    total = mp.mpf(0)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        h, m = (b - a) / 2, (a + b) / 2
        total += h * mp.fsum(w * f(m + h * x) for x, w in _NODES[key])
    return total


_NODES: dict = {}


def panels(lo, hi, points):
    """``[lo, *points inside (lo, hi), hi]``, sorted."""
    return [lo] + sorted(p for p in set(points) if lo < p < hi) + [hi]


def phi_definition(r, k):
    """Direct 2-D quadrature of the definition (Eq. 39-41 with the planar step), r > 0.

    phi' = (2/7)(1/v) int_0^inf N(t) int N(w - v) clip(w, -kt, kt) dw dt with nothing done in
    closed form: a product of Gauss-Legendre rules on panels, the inner one split at the
    sliding thresholds w = +-kt and around the peak w = v, the outer one around t = v/k (the
    Gaussian tails beyond 14 standard deviations and t > 9 are dropped, < 1e-40). 20 digits.
    """
    with mp.workdps(20):
        v = mp.sqrt(3) * r
        near = [v + d for d in (-14, -8, -4, -2, 0, 2, 4, 8, 14)]

        def inner(t):
            a = k * t
            stick = gauss_legendre(lambda w: N(w - v) * w, panels(-a, a, near))
            up = gauss_legendre(lambda w: N(w - v), panels(a, max(a, v + 14), near))
            down = gauss_legendre(lambda w: N(w - v), panels(-a - 10, -a, near)) if a < 10 else 0
            return stick + a * (up - down)

        ts = [v / k * f for f in (mp.mpf(1) / 2, 1, 2)] + [3]
        ts += [max(v + d, 0) / k for d in (-6, -2, 2, 6)]
        outer = gauss_legendre(lambda t: N(t) * inner(t), panels(mp.mpf(0), mp.mpf(9), ts), 4)
        return mp.mpf(2) / 7 * outer / v


def phi_definition_1d(r, k):
    """The definition with the inner mean in closed form, outer integral by tanh-sinh."""
    v = mp.sqrt(3) * r
    return mp.mpf(2) / 7 * mp.quad(lambda t: N(t) * clip_mean(v, k * t), [0, v / k, mp.inf]) / v


# ------------------------------------------------------------------------------------------
# full kinematics (no planar step), rigid body


def full_inner_bessel(v, a):
    """M = E[min(|w|, a) w_1/|w|], w ~ N((v, 0), I_2), polar form with I_1 (r > 0)."""
    f = lambda p: min(p, a) * p * mp.exp(-(p * p + v * v) / 2) * mp.besseli(1, p * v)
    near = [v + d for d in (-14, -8, -4, -2, 0, 2, 4, 8)] + [a]
    return gauss_legendre(f, panels(mp.mpf(0), v + 14, near))


def full_inner_polar(v, a):
    """The same mean by 2-D quadrature over (rho, angle), without the Bessel reduction."""

    def f(p, th):
        dens = mp.exp(-(p * p - 2 * p * v * mp.cos(th) + v * v) / 2) / (2 * mp.pi)
        return min(p, a) * mp.cos(th) * dens * p

    near = [v + d for d in (-14, -8, -4, -2, 0, 2, 4, 8)] + [a]
    rho = panels(mp.mpf(0), v + 14, near)
    return (
        gauss_legendre(lambda p: gauss_legendre(lambda th: f(p, th), [0, mp.pi / 2, mp.pi], 4), rho)
        * 2
    )


def sign_mean_polar(v):
    """E[w_1/|w|], w ~ N((v, 0), I_2), by 2-D Gauss-Legendre quadrature over (rho, angle)."""

    def f(p, th):
        return mp.cos(th) * mp.exp(-(p * p - 2 * p * v * mp.cos(th) + v * v) / 2) * p

    rho = panels(mp.mpf(0), v + 14, [v + d for d in (-8, -4, -2, 0, 2, 4, 8)])
    angle = [0, mp.pi / 4, mp.pi / 2, 3 * mp.pi / 4, mp.pi]
    return gauss_legendre(lambda p: gauss_legendre(lambda th: f(p, th), angle), rho) / mp.pi


def phi_full(r, k):
    """phi' with the full kinematics, (2/7)(1/v) int_0^inf N(t) M(v, kt) dt, r > 0."""
    with mp.workdps(20):
        v = mp.sqrt(3) * r
        ts = [max(v + d, 0) / k for d in (-6, -2, 0, 2, 6, 14)] + [mp.mpf(1) / 2, 1, 2, 4]
        f = lambda t: N(t) * full_inner_bessel(v, k * t)
        return mp.mpf(2) / 7 * gauss_legendre(f, panels(mp.mpf(0), mp.mpf(9), ts)) / v


def phi_full_limit(k):
    """phi' at r = 0, full kinematics, as the v -> 0 limit of the integrand of the definition.

    I_1(rho v)/v -> rho/2, so M(v, a)/v -> int_0^inf min(rho, a) rho^2 exp(-rho^2/2)/2 d rho.
    """
    with mp.workdps(20):

        def inner(a):
            f = lambda p: min(p, a) * p * p * mp.exp(-p * p / 2) / 2
            return gauss_legendre(f, panels(mp.mpf(0), mp.mpf(14), [a, 1, 2, 4, 8]))

        ts = [mp.mpf(d) / k for d in (1, 2, 4, 8, 14)] + [mp.mpf(1) / 2, 1, 2, 4]
        f = lambda t: N(t) * inner(k * t)
        return mp.mpf(2) / 7 * gauss_legendre(f, panels(mp.mpf(0), mp.mpf(9), ts), 4)


def phi_full_r0(k):
    """(2/7)[(1 - c)/2 + (k/4)(1 - k c)]."""
    c = 1 / mp.sqrt(1 + k * k)
    return mp.mpf(2) / 7 * ((1 - c) / 2 + k / 4 * (1 - k * c))


# ------------------------------------------------------------------------------------------
# the paper's working expressions


def phi_series_a5(r, k):
    """Eq. 42 = A5 as printed."""
    sq = mp.sqrt
    poly = 15 + 5 * k**2 * (-4 + 3 * r**2) + 3 * k**4 * (6 - 11 * r**2 + 3 * r**4)
    first = 2 * mp.exp(-3 * r**2 / 2) * k * sq(3 * mp.pi) * r * poly
    second = (
        15
        * sq(2)
        * mp.pi
        * (
            mp.erf(sq(mp.mpf(3) / 2) * r) * k
            - mp.exp(-3 * r**2 / (2 + 2 * k**2))
            * mp.erf(sq(mp.mpf(3) / 2) * k * r / sq(1 + k**2))
            / sq(1 + k**2)
        )
    )
    return (first + second) / (105 * sq(3) * mp.pi**1.5 * r)


EQ44_MFIX = [
    "-0.0012596340709032689",
    "0.10645510095633175",
    "-0.04281476447854031",
    "0.009759402181229842",
    "-0.0012508257938705263",
    "0.00008369829630479206",
    "-0.000002269550565981776",
]
EQ44_PRINTED = [
    "-0.0012596",
    "0.1064551",
    "-0.04281476",
    "0.0097594",
    "-0.0012508258",
    "0.0000836983",
    "-0.00000226955",
]


def eq44(k, coeffs=EQ44_MFIX):
    return mp.polyval([mp.mpf(c) for c in reversed(coeffs)], k)


def eq43(r, k, phi0):
    rb = 4 * k / (7 * mp.sqrt(6 * mp.pi) * phi0)
    if r <= rb:
        return phi0 - 7 * mp.sqrt(6 * mp.pi) * phi0**2 * r / (8 * k)
    return 2 * k / (7 * mp.sqrt(6 * mp.pi) * r)


def phi0_exact(k):
    return 2 * mp.atan(k) / (7 * mp.pi)


def all_sliding(r, k):
    return 2 * k / (7 * mp.sqrt(6 * mp.pi) * r)


# ------------------------------------------------------------------------------------------
# checks


def check_collision():
    section("One collision (Eq. 15-26, 34)")
    # Eq. 34: the no-sliding momentum (2/7) m c~ with m = rho pi d^3 / 6 has the factor pi/21
    report("Eq. 34 first branch: (2/7)(pi/6) = pi/21", mp.mpf(2) / 7 * mp.pi / 6, mp.pi / 21)
    # rigid-body g = psi/7 without sliding: f = (2/7)|c~|/((1+e) c_n), f/mu = |c~|/(k c_n)
    mu, e, cn, ct = mp.mpf("0.3"), mp.mpf("0.9"), mp.mpf(1), mp.mpf("0.4")
    k = mp.mpf(7) / 2 * mu * (1 + e)
    psi = 7 * ct / (k * cn)
    f = (mp.mpf(2) / 7 * ct) / ((1 + e) * cn)
    report("rigid body, no sliding: f/mu = psi/7", f / mu, psi / 7)
    report("psi = 2 tan(theta_ci)/((1+e) mu) = 7 c~_t/(k c_n)", 2 * (ct / cn) / ((1 + e) * mu), psi)
    nu = mp.mpf("0.3")
    kappa = 2 * (1 - nu) / (2 - nu)
    pc = (7 * kappa - 1) / kappa
    gpc = -mp.mpf("0.0074") * pc**3 + mp.mpf("0.0563") * pc**2 + mp.mpf("0.094") * pc
    print(
        f"  info psi_crit(nu=0.3) = {mp.nstr(pc, 8)}, Eq. 21 there = {mp.nstr(gpc, 6)}, "
        f"jump to 1 = {mp.nstr(100 * (1 - gpc), 3)}%"
    )
    report("psi_crit(0.3) = 81/14 = 5.7857...", pc, mp.mpf(81) / 14)
    wu = lambda p: -mp.mpf("0.0074") * p**3 + mp.mpf("0.0563") * p**2 + mp.mpf("0.094") * p
    stationary = mp.findroot(lambda p: mp.diff(wu, p), 5.8)
    print(
        f"  info Eq. 21 at psi = 3: {mp.nstr(wu(3), 4)} (rigid body 3/7 = {mp.nstr(3 / 7, 4)}); "
        f"the cubic increases up to psi = {mp.nstr(stationary, 5)} > psi_crit"
    )


def check_inner_mean():
    section("Inner mean of a clipped Gaussian (planar step)")
    for v, a in [("0.3", "0.5"), ("2", "1"), ("0.01", "3"), ("4", "0.2")]:
        v, a = mp.mpf(v), mp.mpf(a)
        quad = clip_mean_quad(v, a)
        report(f"E[clip(w,-a,a)], v={mp.nstr(v, 3)}, a={mp.nstr(a, 3)}", clip_mean(v, a), quad)
    # the v-derivative of the inner mean is the probability of not sliding
    v, a = mp.mpf("0.8"), mp.mpf("1.3")
    report(
        "d/dv E[clip] = P(v+a) - P(v-a)", mp.diff(lambda x: clip_mean(x, a), v), P(v + a) - P(v - a)
    )


def check_closed_form():
    section("Exact closed form vs sech integral vs quadrature of the definition")
    for r, k in POINTS:
        r, k = mp.mpf(r), mp.mpf(k)
        closed = phi_closed(r, k)
        tag = f"r={mp.nstr(r, 3)}, k={mp.nstr(k, 3)}"
        report(f"closed form vs sech integral, {tag}", closed, phi_sech(r, k), tol=mp.mpf("1e-25"))
        report(
            f"closed form vs definition (inner mean closed), {tag}",
            closed,
            phi_definition_1d(r, k),
            tol=mp.mpf("1e-25"),
        )
    for r, k in POINTS_2D:
        r, k = mp.mpf(r), mp.mpf(k)
        report(
            f"closed form vs 2-D definition, r={mp.nstr(r, 3)}, k={mp.nstr(k, 3)}",
            phi_closed(r, k),
            phi_definition(r, k),
        )
    section("Steps of the derivation")
    for v, k in [("0.5", "0.7"), ("2", "3")]:
        v, k = mp.mpf(v), mp.mpf(k)
        c = 1 / mp.sqrt(1 + k * k)
        stick = no_slide_fraction(v, k)
        report(
            f"int_0^inf N(t)[P(v+kt)-P(v-kt)] dt = 2T(cv,k), v={mp.nstr(v, 2)}, k={mp.nstr(k, 2)}",
            stick,
            2 * owens_t(c * v, k),
        )
        d = d_v_phi(v, k)
        report(
            f"d(v phi')/dv = (4/7) T(cv,k), v={mp.nstr(v, 2)}, k={mp.nstr(k, 2)}",
            d,
            mp.mpf(4) / 7 * owens_t(c * v, k),
        )
        dt = d_owens_t(c * v, k)
        report(
            f"dT/dh = -N(h) erf(ah/sqrt2)/2, h={mp.nstr(c * v, 3)}",
            dt,
            -N(c * v) * mp.erf(k * c * v / mp.sqrt(2)) / 2,
        )
        ts = owens_t_sinh(c * v, k)
        report(f"Owen's T with x = sinh u, h={mp.nstr(c * v, 3)}", ts, owens_t(c * v, k))


def check_limits():
    section("Limits of the exact phi'")
    for k in ["0.01", "0.5", "1", "7", "1000"]:
        k = mp.mpf(k)
        report(
            f"phi'(0,k) = 2 atan(k)/(7 pi) (sech form at r=0), k={mp.nstr(k, 4)}",
            phi_sech(0, k),
            phi0_exact(k),
        )
    with mp.workdps(60):
        k = mp.mpf("2.5")
        report(
            "phi'(0,k) from the closed form at r = 1e-25, k=2.5",
            phi_closed(mp.mpf("1e-25"), k),
            phi0_exact(k),
            tol=mp.mpf("1e-40"),
        )
    k = mp.mpf("1.3")
    for r in ["8", "20"]:
        r = mp.mpf(r)
        report(
            f"r -> inf: phi' -> 2k/(7 sqrt(6 pi) r), r={mp.nstr(r, 3)}, k=1.3",
            phi_closed(r, k),
            all_sliding(r, k),
            tol=mp.mpf("1e-10"),
        )
    r = mp.mpf("0.6")
    for k in ["1e4", "1e8"]:
        k = mp.mpf(k)
        rel = report(
            f"k -> inf: phi' -> 1/7 at r=0.6, k={mp.nstr(k, 2)}",
            phi_sech(r, k),
            mp.mpf(1) / 7,
            tol=10 / k,
        )
        print(f"       (k (1/7 - phi') / (1/7) = {mp.nstr(rel * k, 5)})")
    for r in ["0.6", "3"]:
        r, k = mp.mpf(r), mp.mpf("1e6")
        x = mp.sqrt(mp.mpf(3) / 2) * r
        C = x * mp.erf(x) / mp.sqrt(mp.pi) + mp.erf(x) / (2 * mp.sqrt(mp.pi) * x)
        C += mp.exp(-x * x) / mp.pi
        report(
            f"k -> inf: 1/7 - phi' = C(r)/(7k) + O(1/k^2), r={mp.nstr(r, 2)}, k=1e6",
            (1 - 7 * phi_sech(r, k)) * k,
            C,
            tol=mp.mpf("1e-5"),
        )
    report(
        "slope of that line for r >> 1 vs Eq. 43 with phi'_0 = 1/7: ratio 4/pi",
        (mp.sqrt(3 / (2 * mp.pi)) / 7) / (mp.sqrt(6 * mp.pi) / 56),
        4 / mp.pi,
    )
    k = mp.mpf("1e-4")
    r = mp.mpf("0.8")
    v = mp.sqrt(3) * r
    small_k = mp.mpf(2) / 7 * k * mp.erf(v / mp.sqrt(2)) / (mp.sqrt(2 * mp.pi) * v)
    report(
        "k -> 0: phi' -> all-sliding value, r=0.8, k=1e-4",
        phi_closed(r, k),
        small_k,
        tol=mp.mpf("1e-7"),
    )


def check_full():
    section("Full kinematics (no planar step)")
    v, a = mp.mpf("0.9"), mp.mpf("1.4")
    report(
        "inner mean: Bessel form vs 2-D polar quadrature, v=0.9, a=1.4",
        full_inner_bessel(v, a),
        full_inner_polar(v, a),
    )
    v = mp.mpf("1.3")
    x = v * v / 4
    report(
        "E[w_1/|w|] = sqrt(pi/8) v exp(-v^2/4) [I_0 + I_1](v^2/4), v=1.3",
        mp.sqrt(mp.pi / 8) * v * mp.exp(-x) * (mp.besseli(0, x) + mp.besseli(1, x)),
        sign_mean_polar(v),
    )
    for k in ["0.1", "0.5", "2", "8"]:
        k = mp.mpf(k)
        report(
            f"full, phi'(0,k) = (2/7)[(1-c)/2 + (k/4)(1-kc)], k={mp.nstr(k, 2)}",
            phi_full_limit(k),
            phi_full_r0(k),
        )
    k = mp.mpf("1e-6")
    print(
        f"  info planar/full - 1 at r = 0: k -> 0: {mp.nstr(phi0_exact(k) / phi_full_r0(k) - 1, 4)}"
        f" (4/pi - 1 = {mp.nstr(4 / mp.pi - 1, 4)}); k = 0.5: "
        f"{mp.nstr(phi0_exact(mp.mpf('0.5')) / phi_full_r0(mp.mpf('0.5')) - 1, 4)}"
    )
    for r in ["1", "3"]:
        r, k = mp.mpf(r), mp.mpf("0.5")
        print(
            f"  info planar/full - 1 at r = {mp.nstr(r, 2)}, k = 0.5: "
            f"{mp.nstr(phi_closed(r, k) / phi_full(r, k) - 1, 4)}"
        )
    r, k = mp.mpf("12"), mp.mpf("0.5")
    report(
        "full, r -> inf: phi' -> 2k/(7 sqrt(6 pi) r) (1 - 1/(6 r^2)), r=12, k=0.5",
        phi_full(r, k),
        all_sliding(r, k) * (1 - 1 / (6 * r * r)),
        tol=mp.mpf("1e-5"),
    )


def check_working_expressions():
    section("The paper's working expressions (Eq. 42-44)")
    a5_r = ["0.02", "0.05", "0.1", "0.3", "0.6", "1", "2", "3"]
    for k in ["0.05", "0.1", "0.5", "0.9", "0.95", "1.5"]:
        k = mp.mpf(k)
        worst = max(abs(phi_series_a5(mp.mpf(r), k) / phi_closed(mp.mpf(r), k) - 1) for r in a5_r)
        print(
            f"  info Eq. 42/A5 vs exact, max rel. error over r in [0.02, 3], k={mp.nstr(k, 3)}: "
            f"{mp.nstr(worst, 3)}"
        )
    # the parts of Eq. 40 at r -> 0 (units of sqrt(Theta)): I + III is what Eq. A5 expands
    k, v = mp.mpf("0.7"), mp.mpf("1e-12")
    c = 1 / mp.sqrt(1 + k * k)
    part1 = mp.quad(lambda t: N(t) * v * (P(v + k * t) - P(v - k * t)), [0, mp.inf])
    part3 = mp.quad(lambda t: N(t) * k * t * (P(v - k * t) - P(-v - k * t)), [0, mp.inf])
    part2 = -c * N(c * v) * mp.erf(k * c * v / mp.sqrt(2))
    report(
        "Eq. 40 parts I + III at r -> 0: v [atan k + k/(1+k^2)]/pi, k=0.7",
        (part1 + part3) / v,
        (mp.atan(k) + k / (1 + k * k)) / mp.pi,
        tol=mp.mpf("1e-10"),
    )
    report("Eq. 40 part II (Eq. A1) at r -> 0: -v k/(pi (1+k^2))", part2 / v, -k * c * c / mp.pi)
    # Eq. 43 is the tangent from (0, phi0) to the all-sliding curve: value and slope match
    k = mp.mpf("2")
    phi0 = phi0_exact(k)
    rb = 4 * k / (7 * mp.sqrt(6 * mp.pi) * phi0)
    line = lambda r: phi0 - 7 * mp.sqrt(6 * mp.pi) * phi0**2 * r / (8 * k)
    report("Eq. 43 branch point: line = phi0/2 = hyperbola", line(rb), all_sliding(rb, k))
    report(
        "Eq. 43 branch point: slopes equal (C^1 join)",
        mp.diff(line, rb),
        mp.diff(lambda r: all_sliding(r, k), rb),
    )
    for i, (a, b) in enumerate(zip(EQ44_PRINTED, EQ44_MFIX, strict=True)):
        report(
            f"Eq. 44 printed coefficient {i} vs MFiX's", mp.mpf(a), mp.mpf(b), tol=mp.mpf("5e-5")
        )
    report(
        "MFiX small-k slope 0.09094568176225006 = 2/(7 pi) to 10 digits",
        mp.mpf("0.09094568176225006"),
        2 / (7 * mp.pi),
        tol=mp.mpf("1e-10"),
    )
    print(
        f"  info Eq. 44 at k = 0: {mp.nstr(eq44(0), 6)}; at k = 0.2: {mp.nstr(eq44(0.2), 6)} "
        f"vs 2k/(7 pi) = {mp.nstr(2 * mp.mpf('0.2') / (7 * mp.pi), 6)}"
    )
    root = mp.findroot(eq44, 12)
    print(
        f"  info Eq. 44 at k = 10: {mp.nstr(eq44(10), 6)} (exact {mp.nstr(phi0_exact(10), 6)}); "
        f"it turns negative at k = {mp.nstr(root, 6)}"
    )
    ks = [mp.mpf(j) / 100 for j in range(20, 1001, 5)]
    err = max(abs(eq44(k) / phi0_exact(k) - 1) for k in ks)
    print(f"  info Eq. 44 vs 2 atan(k)/(7 pi), max rel. error on 0.2 <= k <= 10: {mp.nstr(err, 3)}")
    rs = [mp.mpf(j) / 50 for j in range(1, 301)]
    for k in ["0.5", "3"]:
        k = mp.mpf(k)
        e = max(abs(eq43(r, k, phi0_exact(k)) / phi_sech(r, k) - 1) for r in rs[::6])
        print(
            f"  info Eq. 43 with the exact phi'_0, max rel. error over 0 < r <= 6, "
            f"k={mp.nstr(k, 2)}: {mp.nstr(e, 3)}"
        )


def check_wall_terms():
    section("Johnson-Jackson terms (Eq. 29-30), spin (Eq. 46), stress ratio (Eq. 47-48)")
    rho, dp, th, a, am, e, phi, u = (
        mp.mpf(x) for x in ["2500", "1e-3", "0.01", "0.3", "0.65", "0.9", "0.2", "0.5"]
    )
    g0 = 1 / (1 - (a / am) ** (mp.mpf(1) / 3))
    s = dp * ((am / a) ** (mp.mpf(1) / 3) - 1)
    ac = dp**2 * (am / a) ** (mp.mpf(2) / 3)
    m = rho * mp.pi * dp**3 / 6
    s30 = mp.sqrt(3 * th) / s * (phi * m * u) / ac
    report(
        "Eq. 30 = freq x momentum x particles per area",
        s30,
        phi * mp.sqrt(3 * th) * mp.pi * rho * a * u / (6 * am * (1 - (a / am) ** (mp.mpf(1) / 3))),
    )
    report(
        "Eq. 30 = (pi sqrt3/6) rho (alpha g0/alpha_max) sqrt(Theta) phi u",
        s30,
        mp.pi * mp.sqrt(3) / 6 * rho * a * g0 / am * mp.sqrt(th) * phi * u,
    )
    d29 = (mp.pi * rho * dp**3 * th * (1 - e * e) / 4) * mp.sqrt(3 * th) / s / ac
    report(
        "Eq. 29 = (pi sqrt3/4) rho (alpha g0/alpha_max)(1-e^2) Theta^1.5",
        d29,
        mp.pi * mp.sqrt(3) / 4 * rho * a * g0 / am * (1 - e * e) * th**1.5,
    )
    # spin: phi = (1 - R/(2u) du/dn) phi' = phi' (u - R omega)/u with omega = du/dn / 2
    usl, dudn, R = mp.mpf("0.5"), mp.mpf("50"), dp / 2
    report(
        "Eq. 46: (1 - R/(2u) du/dn) = (u_sl - R omega)/u_sl",
        1 - R / (2 * usl) * dudn,
        (usl - R * dudn / 2) / usl,
    )
    # half-range normal impulse and the stress ratio
    report(
        "int_0^inf t N(t) dt = 1/sqrt(2 pi)",
        mp.quad(lambda t: t * N(t), [0, mp.inf]),
        1 / mp.sqrt(2 * mp.pi),
    )
    k = mp.mpf("1.7")
    r = mp.mpf("25")
    report(
        "R = (7/2) sqrt(6 pi) r phi' -> k (r=25, k=1.7)",
        mp.mpf(7) / 2 * mp.sqrt(6 * mp.pi) * r * phi_closed(r, k),
        k,
        tol=mp.mpf("1e-10"),
    )
    print(
        f"  info no-sliding slope of R: this model sqrt(6 pi)/2 = "
        f"{mp.nstr(mp.sqrt(6 * mp.pi) / 2, 6)}, Jenkins (Eq. 48, beta_0 = 0) 3/2"
    )


def check_library():
    section("jaxbc against the same mpmath values (float64)")
    import jax

    jax.config.update("jax_enable_x64", True)
    import jaxbc  # noqa: F401
    from jaxbc.exact import phi_prime_exact
    from jaxbc.quadrature import phi_prime_quadrature

    for r, k in POINTS + [("0", "2.5")]:
        want = phi_sech(mp.mpf(r), mp.mpf(k))
        got = float(phi_prime_exact(float(r), float(k)))
        report(f"jaxbc exact, r={r}, k={k}", got, want, tol=mp.mpf("1e-15"))
    for k in ["0.1", "0.5", "2", "8"]:
        got = float(phi_prime_quadrature(0.0, float(k), kinematics="full"))
        report(
            f"jaxbc quadrature, full kinematics, r=0, k={k}",
            got,
            phi_full_r0(mp.mpf(k)),
            tol=mp.mpf("1e-9"),
        )


def main(argv):
    start = time.perf_counter()
    check_collision()
    check_inner_mean()
    check_closed_form()
    check_limits()
    check_full()
    check_working_expressions()
    check_wall_terms()
    if "--with-jaxbc" in argv:
        check_library()
    print(f"\n{len(FAILURES)} failure(s); {time.perf_counter() - start:.1f} s")
    for name in FAILURES:
        print(f"  FAILED: {name}")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
