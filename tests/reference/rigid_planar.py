"""High-precision reference for the rigid-body, planar effective specularity coefficient.

Evaluates the *integral definition* (docs/model.md, Eq. 39-41), not the closed form:

    phi'(r, k) = (2/7) (1/v) int_0^inf N(t) M(v, k t) dt,   v = sqrt(3) r,
    M(v, a) = E[clip(w, -a, a)],  w ~ N(v, 1),

with the elementary truncated-Gaussian mean for M, and the derivatives obtained by
differentiating under the integral sign (dM/dv = P(v+a) - P(v-a), dM/da = P(v-a) + P(v+a) - 1).
At r = 0 the limit dM/dv|_0 = erf(a/sqrt2) is used.
"""

from __future__ import annotations

import mpmath as mp

DPS = 40


def _N(x):
    return mp.exp(-x * x / 2) / mp.sqrt(2 * mp.pi)


def _P(x):
    return mp.ncdf(x)


def _M(v, a):
    return -a + (v + a) * _P(v + a) + _N(v + a) - (v - a) * _P(v - a) - _N(v - a)


def _breaks(v, k):
    pts = {mp.mpf(0), mp.inf}
    if k > 0 and v > 0:
        t0 = v / k
        pts.add(t0)
        for s in (-4, -1, 1, 4):
            t = t0 + s / k
            if t > 0:
                pts.add(t)
    if k > 1:
        pts.add(1 / k)
    return sorted(pts)


def phi_prime(r, k, dps=DPS, derivatives=True):
    """Return (phi', d phi'/dr, d phi'/dk) as mpmath numbers.

    With `derivatives=False`, (phi', None, None): the same phi' (the same quadrature, to the
    last digit), without the two quadratures of the derivatives (a third of the time).
    """
    with mp.workdps(dps):
        r = abs(mp.mpf(r))
        k = mp.mpf(k)
        v = mp.sqrt(3) * r
        pts = _breaks(v, k)
        if r == 0:
            val = 2 * mp.quad(lambda t: _N(t) * mp.erf(k * t / mp.sqrt(2)), pts) / 7
            if not derivatives:
                return val, None, None
            dk = 2 * mp.quad(lambda t: _N(t) * t * 2 * _N(k * t), pts) / 7
            return val, mp.mpf(0), dk
        quad = lambda f: mp.quad(f, pts, maxdegree=10)  # noqa: E731
        mean = quad(lambda t: _N(t) * _M(v, k * t))
        val = 2 * mean / (7 * v)
        if not derivatives:
            return val, None, None
        dmean_dv = quad(lambda t: _N(t) * (_P(v + k * t) - _P(v - k * t)))
        dmean_dk = quad(lambda t: _N(t) * t * (_P(v - k * t) + _P(v + k * t) - 1))
        dv = 2 * dmean_dv / (7 * v) - val / v
        dk = 2 * dmean_dk / (7 * v)
        return val, dv * mp.sqrt(3), dk
