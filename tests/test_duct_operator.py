"""The duct's discrete diffusion operator on a manufactured solution: observed orders.

The library's own face fluxes (`_flux`), divergence (`_divergence`), outward wall gradients
(`_outward_gradients`) and symmetry rows (`_symmetry_rows`) applied to smooth fields whose
fluxes and divergence are derived by hand (`f = g(x) k(y)`, coefficient `c(x, y)`), on a
quarter-like grid in `x` (symmetry plane at `x = 0`, wall at `x = 1`) and a full one in `y`
(walls at `y = -+b`), so that every boundary kind is on the grid. Grids of 32, 64 and 128
cells a side; the observed order `log2(e_n / e_2n)` of the maximum error.

Taylor expansion on paper gives what each must show: every face flux, interior and wall,
`O(h^2)` (centred: `h^2 (c'' f'/8 + c f'''/24)`; one-sided wall gradient `(8 f_w - 9 f_1 +
f_2)/(3h) = -f'(0) + h^2 f'''/8`); the divergence `O(h^2)` in every cell away from a wall,
the cells beside the symmetry plane included for a field even about it (as the solution
is); in the cells beside a wall the two face errors differ in their leading constant, so
the divergence there is `O(h)` (`h (c f'''/12 - c'' f'/8)`), which the volume-weighted mean
error, `O(h^2)`, shows is confined to a layer of one cell; the symmetry row as a gradient
estimate `(8 f_s - 9 f_1 + f_2)/(3h)` of `df/dn = 0`, `O(h^2)` (`h^2 f'''(0)/8`) for a field
with `f'(0) = 0`, `f'''(0) != 0`.
"""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbc._src.solvers.duct import (
    _Axis,
    _divergence,
    _flux,
    _outward_gradients,
    _symmetry_rows,
)

B = 0.7  # y walls at -+B; x: symmetry at 0, wall at 1
GRIDS = (32, 64, 128)


def g(x, odd):  # g'(0) = 0; g'''(0) = 1.8 with `odd` (else g is even about x = 0)
    return jnp.cos(x) + (0.3 * x**3 if odd else 0.1 * x**4)


def g1(x):
    return -jnp.sin(x) + 0.4 * x**3


def g2(x):
    return -jnp.cos(x) + 1.2 * x**2


def k(y):
    return jnp.exp(0.5 * y) + 0.3 * y**3


def k1(y):
    return 0.5 * jnp.exp(0.5 * y) + 0.9 * y**2


def k2(y):
    return 0.25 * jnp.exp(0.5 * y) + 1.8 * y


def c(x, y):  # even about x = 0, as the solution's coefficients are
    return 1.0 + 0.5 * x**2 + 0.2 * y + 0.1 * y**2


@functools.partial(jax.jit, static_argnums=0)
def _errors(n):
    ax, ay = _Axis.make(n, 1.0, False), _Axis.make(n, B, True)
    dt = jnp.float64
    X, Y = jnp.meshgrid(ax.nodes(dt), ay.nodes(dt), indexing="ij")
    f, coef = g(X, False) * k(Y), c(X, Y)
    fx, fy = _flux(coef, f, 0, ax), _flux(coef, f, 1, ay)
    xc, yc = ax.centres(dt), ay.centres(dt)
    xf, yf = jnp.arange(n + 1, dtype=dt) * ax.h, -B + jnp.arange(n + 1, dtype=dt) * ay.h
    XF, YC = jnp.meshgrid(xf, yc, indexing="ij")
    XC, YF = jnp.meshgrid(xc, yf, indexing="ij")
    flux = jnp.maximum(jnp.max(jnp.abs(fx - c(XF, YC) * g1(XF) * k(YC))),
                       jnp.max(jnp.abs(fy - c(XC, YF) * g(XC, False) * k1(YF))))  # fmt: skip
    XC, YC = jnp.meshgrid(xc, yc, indexing="ij")
    # div(c grad f) = c_x g' k + c g'' k + c_y g k' + c g k''
    gx, cc = g(XC, False), c(XC, YC)
    exact = (XC * g1(XC) * k(YC) + cc * g2(XC) * k(YC) + (0.2 + 0.2 * YC) * gx * k1(YC)
             + cc * gx * k2(YC))  # fmt: skip
    e = jnp.abs(_divergence(fx, fy, ax.h, ay.h) - exact)
    # outward normal derivatives: +df/dx at x = 1, -df/dy at y = -B, +df/dy at y = +B
    normal = jnp.concatenate([g1(1.0) * k(yc), -g(xc, False) * k1(-B), g(xc, False) * k1(B)])
    grad = jnp.max(jnp.abs(_outward_gradients(f, ax, ay) - normal))
    fo = g(X, True) * k(Y)
    ((_, row),) = _symmetry_rows(jnp.stack([fo] * 4, axis=-1), ax, ay)
    return dict(
        flux=flux,
        away=jnp.max(e[:-1, 1:-1]),  # every cell not beside a wall (the symmetry's included)
        beside_symmetry=jnp.max(e[0, 1:-1]),
        beside_wall=jnp.maximum(jnp.max(e[-1]), jnp.maximum(jnp.max(e[:, 0]), jnp.max(e[:, -1]))),
        mean=jnp.mean(e),
        wall_gradient=grad,
        symmetry_gradient=jnp.max(jnp.abs(8.0 * row[:, 0] / (3.0 * ax.h))),
    )


@pytest.fixture(scope="module")
def orders():
    errors = [jax.tree_util.tree_map(float, _errors(n)) for n in GRIDS]
    return {key: [np.log2(a[key] / b[key]) for a, b in zip(errors, errors[1:], strict=False)]
            for key in errors[0]}  # fmt: skip


@pytest.mark.parametrize(
    ("key", "order"),
    [("flux", 2.0), ("away", 2.0), ("beside_symmetry", 2.0), ("mean", 2.0),
     ("wall_gradient", 2.0), ("symmetry_gradient", 2.0), ("beside_wall", 1.0)],
)  # fmt: skip
def test_observed_order(orders, key, order):
    # measured (32-64-128): flux 1.97, 1.99; away 1.91, 1.96; beside the symmetry 1.95,
    # 1.97; mean 1.95, 1.97; wall gradient 1.98, 1.99; symmetry gradient 1.99, 2.00;
    # beside a wall 0.96, 0.98
    assert all(order - 0.2 <= p <= order + 0.2 for p in orders[key]), orders[key]


def test_symmetry_row_leading_error():
    # (8 f_s - 9 f_1 + f_2)/(3h) = h^2 f'''(0)/8 + O(h^3): 1.8 h^2/8 times max k on the cells
    n = GRIDS[-1]
    yc = _Axis.make(n, B, True).centres(jnp.float64)
    leading = 1.8 / 8 / n**2 * float(jnp.max(k(yc)))
    np.testing.assert_allclose(float(_errors(n)["symmetry_gradient"]), leading, rtol=0.02)
