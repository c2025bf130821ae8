"""Float32 against float64 of the same method, on grids that include the formerly bad regions.

The float64 paths are checked against mpmath by tests/test_quadrature.py and tests/test_exact.py;
here the float32 path must follow them. The points are float32-representable, so both dtypes see
the same inputs and the differences are the float32 computation's own rounding. Bounds: those
measured on the dense grid of benchmarks/float32_accuracy.py, with a little margin.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxbc
from jaxbc.exact import phi_prime_exact_and_partials
from jaxbc.quadrature import phi_prime_quadrature

# v = sqrt(3) r just above the old small-v switch (3e-2) with a = k t tiny was the worst region
# of float32 quadrature (6e-3 at r = 0.025, k = 1.06e-4); the slide term lost digits at large k
# (5e-6 at r = 2.98, k = 764).
R_BAD = [0.0183, 0.0199, 0.0253, 0.3, 2.98, 3.5]
K_BAD = [1.06e-4, 3.8e-4, 1e-3, 0.0442, 764.0]


def _grid(nr, nk, r_extra=(), k_extra=()):
    r = np.concatenate([[0.0], np.geomspace(1e-4, 1e3, nr), r_extra])
    k = np.concatenate([np.geomspace(1e-4, 1e3, nk), k_extra])
    R, K = (a.ravel() for a in np.meshgrid(r, k, indexing="ij"))
    return R.astype(np.float32), K.astype(np.float32)


def _rel(a, b):
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return np.abs(a - b) / np.abs(b)


def _check(f, R, K, bound):
    p32 = np.asarray(f(jnp.asarray(R), jnp.asarray(K)))
    p64 = np.asarray(f(jnp.asarray(R, jnp.float64), jnp.asarray(K, jnp.float64)))
    assert p32.dtype == np.float32 and np.all(np.isfinite(p32))
    err = _rel(p32, p64)
    i = int(np.argmax(err))
    assert err[i] < bound, f"max rel. diff {err[i]:.2e} at r = {R[i]}, k = {K[i]}"


def test_quadrature_rigid_planar_float32():
    """Values within 1e-5 of float64, partials finite and close (in units of phi/r and phi/k:
    the partials vanish at r = 0). One compiled function per dtype for both."""
    R, K = _grid(50, 36, R_BAD, K_BAD)

    def f(a, b):
        return phi_prime_quadrature(a, b)

    vg = jax.jit(lambda a, b: (f(a, b), *jax.grad(lambda x, y: f(x, y).sum(), (0, 1))(a, b)))
    p32, dr32, dk32 = (np.asarray(x) for x in vg(jnp.asarray(R), jnp.asarray(K)))
    p64, dr64, dk64 = (np.asarray(x) for x in vg(jnp.asarray(R, float), jnp.asarray(K, float)))
    assert p32.dtype == np.float32
    assert np.all(np.isfinite(p32)) and np.all(np.isfinite(dr32)) and np.all(np.isfinite(dk32))
    err = _rel(p32, p64)
    i = int(np.argmax(err))
    assert err[i] < 1e-5, f"max rel. diff {err[i]:.2e} at r = {R[i]}, k = {K[i]}"
    assert np.max(np.abs(dr32 - dr64) * R / p64) < 1e-5
    assert np.max(np.abs(dk32 - dk64) * K / p64) < 1e-5


def test_quadrature_wu_planar_float32():
    R, K = _grid(16, 12, R_BAD, K_BAD)
    f = jax.jit(lambda a, b: phi_prime_quadrature(a, b, law="wu"))
    _check(f, R, K, 1e-5)


@pytest.mark.parametrize("law", ["rigid", "wu"])
def test_quadrature_full_float32(law):
    r = np.array([0.0, 0.0199, 0.3, 3.3, 100.0], np.float32)
    k = np.array([1.06e-4, 1e-3, 0.1, 10.0, 1e3], np.float32)
    R, K = (a.ravel() for a in np.meshgrid(r, k, indexing="ij"))
    f = jax.jit(lambda a, b: phi_prime_quadrature(a, b, law=law, kinematics="full"))
    _check(f, R, K, 1e-5)


def test_exact_float32():
    """Values and both partials; the region-2 end (0.82, 0.044) was 5e-6 before (now 4.7e-7
    on the dense grid, ~8 float32 roundings)."""
    R, K = _grid(60, 45, [0.817, 0.819, 3.36], [0.0442, 0.0841, 0.2917])
    o32 = phi_prime_exact_and_partials(jnp.asarray(R), jnp.asarray(K))
    o64 = phi_prime_exact_and_partials(jnp.asarray(R, float), jnp.asarray(K, float))
    for a, b, bound in zip(o32, o64, (1e-6, 2e-6, 2e-6), strict=True):
        a, b = np.asarray(a), np.asarray(b)
        assert a.dtype == np.float32 and np.all(np.isfinite(a))
        nz = b != 0
        assert np.all(a[~nz] == 0)
        assert np.max(_rel(a[nz], b[nz])) < bound


@pytest.mark.parametrize("law,bound", [("rigid", 1e-6), ("wu", 5e-5)])
def test_surrogate_float32(law, bound):
    """The Wu et al. surrogate is refused beyond its stated k <= 10; there its float32 error is
    the rounding of its rational function, measured, not improved here."""
    R, K = _grid(60, 45, R_BAD, K_BAD)
    if law == "wu":  # the Wu surrogate's stated range
        R, K = R[K <= 10], K[K <= 10]

    def f(a, b):
        return jaxbc.effective_specularity(a, b, law=law, method="surrogate")

    _check(jax.jit(f), R, K, bound)
