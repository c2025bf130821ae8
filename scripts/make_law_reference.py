"""High-precision reference values of phi'(r, k) for the Wu et al. law and the full kinematics.

Writes ``jaxbc/data/law_reference.json``. The integral definition (docs/model.md, Eq. 39-41) is

    phi'(r, k) = (2/7) (1/v) int_0^inf dt N(t) E_w[ k t g(7|w|/(k t)) s(w) ],   v = sqrt(3) r,

with ``s(w) = sign(w)``, ``w ~ N(v, 1)`` (planar) or ``s(w) = w_1/|w|``, ``w ~ N((v, 0), I_2)``
(full; the angular mean gives the Bessel function I_1). Here the two integrals are taken in the
other order (Fubini), which is independent of the library's outer-t / inner-w scheme:

    G(x) = int_0^inf N(t) k t g(7 x/(k t)) dt                       (split at g's kinks)
    planar: phi' = (2/7) (1/v) int_0^inf [N(x - v) - N(x + v)] G(x) dx
    full:   phi' = (2/7) (1/v) int_0^inf x exp(-(x^2 + v^2)/2) I_1(x v) G(x) dx

with ``G`` in closed form (``G_quad`` checks it), and at r = 0 the limits
``[N(x-v) - N(x+v)]/v -> 2 x N(x)``, ``x exp(-(x^2+v^2)/2) I_1(xv)/v -> x^2 exp(-x^2/2)/2``.
mpmath, 30 digits, tanh-sinh on
pieces. Derivatives: central differences (step 1e-6 relative) of these values.

Run: ``python scripts/make_law_reference.py`` (a few minutes).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import mpmath as mp

OUT = Path(__file__).resolve().parents[1] / "jaxbc" / "data" / "law_reference.json"
DPS = 30
R_GRID = ("0", "0.05", "0.3", "1", "2.5", "5", "10")
K_GRID = ("0.1", "0.4", "1", "2.5", "5", "10")
DERIV_POINTS = (("0.3", "0.4"), ("1", "2.5"), ("2.5", "1"), ("5", "10"), ("0", "1"))
WU = (mp.mpf("0.094"), mp.mpf("0.0563"), mp.mpf("-0.0074"))


def psi_crit(nu):
    kappa = 2 * (1 - nu) / (2 - nu)
    return (7 * kappa - 1) / kappa


def law_g(law, nu):
    if law == "rigid":
        return (lambda p: min(p / 7, mp.mpf(1))), mp.mpf(7)
    pc = psi_crit(nu)
    c1, c2, c3 = WU
    return (lambda p: ((c3 * p + c2) * p + c1) * p if p < pc else mp.mpf(1)), pc


def _N(x):
    return mp.exp(-x * x / 2) / mp.sqrt(2 * mp.pi)


def G(x, k, law, psi_b):
    """``int_0^inf N(t) k t g(7x/(kt)) dt`` in closed form (g = 1 for t < t_b, polynomial above).

    ``int_0^T t N = N(0) - N(T)``, ``int_T^inf N = Q(T)``,
    ``int_T^inf N/t = E_1(T^2/2)/(2 sqrt(2 pi))``, ``int_T^inf N/t^2 = N(T)/T - Q(T)``.
    """
    if x == 0:
        return mp.mpf(0)
    tb = 7 * x / (k * psi_b)
    q = mp.ncdf(-tb)
    head = k * (_N(0) - _N(tb))
    if law == "rigid":
        return head + x * q
    c1, c2, c3 = WU
    inv_t = mp.e1(tb * tb / 2) / (2 * mp.sqrt(2 * mp.pi))
    inv_t2 = _N(tb) / tb - q
    return head + 7 * c1 * x * q + 49 * c2 * x * x / k * inv_t + 343 * c3 * x**3 / k**2 * inv_t2


def G_quad(x, k, g, psi_b):
    """``G`` by quadrature (a check of the closed form)."""
    if x == 0:
        return mp.mpf(0)
    tb = 7 * x / (k * psi_b)
    return mp.quad(lambda t: _N(t) * k * t * g(7 * x / (k * t)), [0, tb, mp.inf])


def phi_prime(r, k, law="wu", kinematics="planar", nu="0.3"):
    with mp.workdps(DPS):
        r, k, nu = abs(mp.mpf(r)), mp.mpf(k), mp.mpf(nu)
        g, psi_b = law_g(law, nu)
        v = mp.sqrt(3) * r
        if kinematics == "planar":
            if v == 0:
                ker = lambda x: 2 * x * _N(x)  # noqa: E731
            else:
                ker = lambda x: (_N(x - v) - _N(x + v)) / v  # noqa: E731
        else:
            if v == 0:
                ker = lambda x: x * x * mp.exp(-x * x / 2) / 2  # noqa: E731
            else:
                ker = lambda x: x * mp.exp(-(x * x + v * v) / 2) * mp.besseli(1, x * v) / v  # noqa: E731
        pts = sorted({mp.mpf(0), v, mp.inf} | {v + s for s in (-3, 3, 8) if v + s > 0})
        return 2 * mp.quad(lambda x: ker(x) * G(x, k, law, psi_b), pts) / 7


def _fd(args, index, rel="1e-6"):
    """Central difference of ``phi_prime(*args)`` in argument ``index``."""
    x = mp.mpf(args[index])
    h = mp.mpf(rel) * max(abs(x), mp.mpf(1))
    lo, hi = list(args), list(args)
    lo[index], hi[index] = x - h, x + h
    return (phi_prime(*hi) - phi_prime(*lo)) / (2 * h)


def main():
    out = {"description": __doc__.strip().splitlines()[0], "dps": DPS, "values": [], "grads": []}
    combos = (("wu", "planar"), ("rigid", "full"), ("wu", "full"))
    for law, kin in combos:
        for r in R_GRID:
            for k in K_GRID:
                val = phi_prime(r, k, law, kin)
                out["values"].append(
                    {"law": law, "kinematics": kin, "r": r, "k": k, "phi": mp.nstr(val, 20)}
                )
            print(law, kin, "r =", r, file=sys.stderr, flush=True)
        for r, k in DERIV_POINTS:
            with mp.workdps(DPS):
                row = {"law": law, "kinematics": kin, "r": r, "k": k}
                args = (r, k, law, kin, "0.3")
                row["dr"] = mp.nstr(_fd(args, 0), 15) if mp.mpf(r) != 0 else "0"
                row["dk"] = mp.nstr(_fd(args, 1), 15)
                if law == "wu":
                    row["dnu"] = mp.nstr(_fd(args, 4), 15)
                out["grads"].append(row)
    OUT.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {OUT}", file=sys.stderr)


if __name__ == "__main__":
    main()
