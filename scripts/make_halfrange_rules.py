"""Generate ``jaxbc/data/halfrange_gh.json``: half-range Gauss–Hermite and Gauss–Legendre rules.

Half-range Gauss–Hermite: nodes ``t_i`` and weights ``w_i`` with
``sum_i w_i f(t_i) = int_0^inf exp(-t^2/2) f(t) dt`` exactly for polynomials of degree
``< 2n``. The recurrence coefficients of the orthogonal polynomials come from the moments
``mu_j = 2^((j-1)/2) Gamma((j+1)/2)`` by Chebyshev's algorithm in high precision (it loses about
``0.7 n`` digits, so we work with ``4 n + 60`` digits); the nodes are the eigenvalues of the Jacobi
matrix (a float64 first guess polished by Newton's method on the three-term recurrence in mpmath)
and the weights follow from Christoffel's formula. Gauss–Legendre rules on ``[-1, 1]`` are made
the same way (Newton on the Legendre recurrence). Everything is rounded to float64 only at the
end, so the file is reproducible bit for bit.

Run: ``python scripts/make_halfrange_rules.py`` (a few seconds).
"""

from __future__ import annotations

import json
from pathlib import Path

import mpmath as mp
import numpy as np

SIZES = (4, 6, 8, 10, 12, 16, 20, 24, 28, 32, 40, 48, 64)
OUT = Path(__file__).resolve().parents[1] / "jaxbc" / "data" / "halfrange_gh.json"


def _moments(m):
    return [mp.power(2, mp.mpf(j - 1) / 2) * mp.gamma(mp.mpf(j + 1) / 2) for j in range(m)]


def _chebyshev(mom, n):
    """Recurrence coefficients ``alpha_k, beta_k`` (k < n) from ``2n`` moments."""
    sig_prev = [mp.mpf(0)] * (2 * n)
    sig = list(mom[: 2 * n])
    alpha = [mom[1] / mom[0]]
    beta = [mom[0]]
    for k in range(1, n):
        new = [mp.mpf(0)] * (2 * n)
        for ell in range(k, 2 * n - k):
            new[ell] = sig[ell + 1] - alpha[k - 1] * sig[ell] - beta[k - 1] * sig_prev[ell]
        alpha.append(new[k + 1] / new[k] - sig[k] / sig[k - 1])
        beta.append(new[k] / sig[k - 1])
        sig_prev, sig = sig, new
    return alpha, beta


def _orthonormal_values(x, alpha, beta, n):
    """``p_0..p_n`` orthonormal at ``x`` and ``p_n'``."""
    p_prev, p = mp.mpf(0), 1 / mp.sqrt(beta[0])
    d_prev, d = mp.mpf(0), mp.mpf(0)
    vals = [p]
    for k in range(n):
        sb = mp.sqrt(beta[k + 1]) if k + 1 < len(beta) else None
        if sb is None:
            raise ValueError
        p_next = ((x - alpha[k]) * p - (mp.sqrt(beta[k]) if k else 0) * p_prev) / sb
        d_next = ((x - alpha[k]) * d + p - (mp.sqrt(beta[k]) if k else 0) * d_prev) / sb
        p_prev, p, d_prev, d = p, p_next, d, d_next
        vals.append(p)
    return vals, d


def _gauss(alpha, beta, n):
    """Nodes and weights of the n-point Gauss rule for recurrence ``alpha, beta`` (len n + 1)."""
    a = np.array([float(x) for x in alpha[:n]])
    b = np.array([float(mp.sqrt(x)) for x in beta[1:n]])
    guess = np.linalg.eigvalsh(np.diag(a) + np.diag(b, 1) + np.diag(b, -1))
    nodes, weights = [], []
    for x0 in guess:
        x = mp.mpf(x0)
        for _ in range(100):
            vals, d = _orthonormal_values(x, alpha, beta, n)
            dx = vals[n] / d
            x -= dx
            if abs(dx) < mp.mpf(10) ** (-mp.mp.dps + 10) * (1 + abs(x)):
                break
        vals, _ = _orthonormal_values(x, alpha, beta, n)
        nodes.append(x)
        weights.append(1 / mp.fsum(v * v for v in vals[:n]))
    return nodes, weights


def halfrange_hermite(n):
    with mp.workdps(4 * n + 60):
        alpha, beta = _chebyshev(_moments(2 * n + 2), n + 1)
        nodes, weights = _gauss(alpha, beta, n)
        # check: the rule integrates the moments up to degree 2n-1
        mom = _moments(2 * n)
        err = max(
            abs(mp.fsum(w * x**j for x, w in zip(nodes, weights, strict=True)) - mom[j]) / mom[j]
            for j in range(2 * n)
        )
        assert err < mp.mpf(10) ** (-30), (n, err)
        return [float(x) for x in nodes], [float(w) for w in weights]


def legendre(n):
    with mp.workdps(60):
        alpha = [mp.mpf(0)] * (n + 1)
        beta = [mp.mpf(2)] + [mp.mpf(k * k) / (4 * k * k - 1) for k in range(1, n + 1)]
        nodes, weights = _gauss(alpha, beta, n)
        return [float(x) for x in nodes], [float(w) for w in weights]


def main():
    data = {
        "description": (
            "Half-range Gauss-Hermite rules (weight exp(-t^2/2) on [0, inf)) and Gauss-Legendre "
            "rules on [-1, 1], float64, from scripts/make_halfrange_rules.py."
        ),
        "sizes": list(SIZES),
        "halfrange_hermite": {},
        "legendre": {},
    }
    for n in SIZES:
        for name, rule in (("halfrange_hermite", halfrange_hermite), ("legendre", legendre)):
            nodes, weights = rule(n)
            data[name][str(n)] = {"nodes": nodes, "weights": weights}
    OUT.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
