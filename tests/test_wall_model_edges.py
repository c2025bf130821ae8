"""Wall models and the exact method at their edges (issues 23 and 24), against mpmath.

References, all independent of the library:

- the mpmath table jaxbc/data/law_reference.json (scripts/make_law_reference.py, 30 digits) for
  the Wu et al. law and the full kinematics; tests/reference/rigid_planar.py (the integral
  definition, mpmath) for the rigid body with the planar step;
- at the smallest friction, the limit derived on paper from the integral definition
  (docs/model.md, Eq. 39-41): with `a = k t`, `M(v, a) = E[clip(w, -a, a)]` is odd in `a`,
  `M = a erf(v/sqrt2) - a^3 v N(v)/3 + O(a^5)`, and `int_0^inf N(t) t dt = 1/sqrt(2 pi)`,
  `int_0^inf N(t) t^3 dt = 2/sqrt(2 pi)` give, planar,
  `phi' = (2/7) [k erf(v/sqrt2)/(v sqrt(2 pi)) - (2/3) k^3 N(v)/sqrt(2 pi)] (1 + O(k^4))`.
  For every law with `g -> 1` every collision slides as `k -> 0` (`psi = 7 c_t/(k c_n)`
  grows without bound), so `phi' = k F(r) (1 + O(k^2))` with `F` that of Coulomb sliding:
  planar as above, full `F = (2/7) (1/sqrt(2 pi)) int_0^inf x exp(-(x^2+v^2)/2) I_1(x v)/v dx`
  (the table script's kernel with `G(x) = k/sqrt(2 pi)`). mpmath cannot take the integral
  definition itself at `k = 1e-300` (its cancellation needs 350 digits); at `k = 1e-8` it
  can, and the paper limit is checked against it there.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import mpmath as mp
import numpy as np
import pytest

from jaxbc import wall_model
from jaxbc._src.methods.quadrature import quadrature_phi_prime
from jaxbc._src.methods.wall_model import (
    DEFAULT_RTOL,
    FLOORS,
    K_LINEAR,
    METHOD_NODES,
    REFERENCE_ERRORS,
)
from jaxbc.apps.scene import render, scene
from jaxbc.collision import RigidBody, WuEtAl
from jaxbc.exact import phi_prime_exact
from tests.reference.rigid_planar import phi_prime as mp_rigid_planar

ROOT = Path(__file__).parents[1]
REF = json.loads((ROOT / "jaxbc" / "data" / "law_reference.json").read_text())
CASES = [("rigid", "planar"), ("wu", "planar"), ("rigid", "full"), ("wu", "full")]
KIND = {("rigid", "planar"): "exact"}  # the others: "known" (quadrature, closed-form kernels)


def _kind(law, kin):
    return KIND.get((law, kin), "known")


def _law(name, k, e=1.0, dtype=float):
    """A law with `k = (7/2) mu (1 + e)`."""
    mu = k / (3.5 * (1.0 + e))
    return (RigidBody if name == "rigid" else WuEtAl)(dtype(mu), dtype(e))


def _sliding_limit(r, k, kinematics, dps=50):
    """`phi'(r, k)` to relative `O(k^2)` (`O(k^4)` planar): the paper limit of the module notes."""
    with mp.workdps(dps):
        r, k = abs(mp.mpf(r)), mp.mpf(k)
        v = mp.sqrt(3) * r
        s2p = mp.sqrt(2 * mp.pi)
        if kinematics == "planar":
            if v == 0:  # the limit of the expression below: 2 atan(k)/(7 pi) to O(k^5)
                return 2 * k / (7 * mp.pi) * (1 - k * k / 3)
            head = mp.erf(v / mp.sqrt(2)) / (v * s2p)
            return (2 * k / 7) * (head - (2 * k * k / 3) * mp.npdf(v) / s2p)
        if v == 0:
            ker = lambda x: x * x * mp.exp(-x * x / 2) / 2  # noqa: E731
        else:
            ker = lambda x: x * mp.exp(-(x * x + v * v) / 2) * mp.besseli(1, x * v) / v  # noqa
        pts = sorted({mp.mpf(0), v, mp.inf} | {v + s for s in (-3, 3, 8) if v + s > 0})
        return (2 * k / (7 * s2p)) * mp.quad(ker, pts)


def _rel(got, ref):
    return float(abs(mp.mpf(float(got)) / ref - 1))


# ---------------------------------------------------------------------------------------------
# Issue 23, class 4: the smallest friction


def test_smallest_friction_limit_matches_the_integral_definition():
    # the paper limit against mpmath's integral definition where mpmath can take it
    for r in ("0", "6.3e-5", "1", "10"):
        ref = mp_rigid_planar(r, "1e-8", dps=50, derivatives=False)[0]
        assert abs(_sliding_limit(r, "1e-8", "planar") / ref - 1) < 1e-30, r


@pytest.mark.parametrize("k", [1e-300, 3.5e-300, 1e-200, 1e-20, 1e-8])
def test_smallest_friction_exact_against_mpmath(k):
    # k = 3.5e-300, r = 6.3e-5 was flat at phi'(0, k), 2e-9 off where 1e-13 is stated: the
    # series' terms k x^(2n) fell below the normal range and were flushed to zero.
    r = np.concatenate([[0.0], np.geomspace(1e-8, 10.0, 19), [6.3e-5]])
    got = np.asarray(phi_prime_exact(r, k))
    if k >= 1e-8:
        refs = [mp_rigid_planar(x, k, dps=50, derivatives=False)[0] for x in r[::4]]
        r, got = r[::4], got[::4]
    else:
        refs = [_sliding_limit(x, k, "planar") for x in r]
    err = max(_rel(g, ref) for g, ref in zip(got, refs, strict=True))
    assert err <= REFERENCE_ERRORS[("exact", "planar")], (k, err)


@pytest.mark.parametrize("law_name,kin", CASES)
def test_smallest_friction_wall_model_every_law_and_kinematics(law_name, kin):
    # `wall_model(RigidBody(1e-300, 0.0), rtol=1e-12)` "reached only 1.32e-07": its
    # coefficients, ~1e-301 and smaller, were flushed to zero. Every law and kinematics now
    # builds at its floor, its certificate bounds the error against the truth.
    law = (RigidBody if law_name == "rigid" else WuEtAl)(1e-300, 0.0)
    rtol = FLOORS[_kind(law_name, kin)]
    model = wall_model(law, kinematics=kin, rtol=rtol)
    k = 3.5e-300
    assert float(model.gain) == pytest.approx(k / K_LINEAR, rel=1e-15)
    cert = float(model.max_rel_error)
    assert REFERENCE_ERRORS[(_kind(law_name, kin), kin)] <= cert <= rtol
    r = np.array([0.0, 6.3e-5, 1e-3, 0.3, 1.0, 3.0, 10.0, 1e3])
    got = np.asarray(model(r))
    err = max(_rel(g, _sliding_limit(x, k, kin, dps=30)) for g, x in zip(got, r, strict=True))
    assert err <= cert, (err, cert)


def test_smallest_friction_frictionless_wall_is_still_the_exact_zero():
    model = wall_model(RigidBody(0.0, 0.5), rtol=1e-10)
    assert float(model.max_rel_error) == 0.0 and float(model.gain) == 0.0
    assert np.all(np.asarray(model(np.array([0.0, 1.0, 1e6]))) == 0.0)


# ---------------------------------------------------------------------------------------------
# Issue 24, item 2: the certificate bounds the true error


def _table(law_name, kin, k=None):
    rows = [x for x in REF["values"] if x["law"] == law_name and x["kinematics"] == kin]
    if k is not None:
        rows = [x for x in rows if float(x["k"]) == k]
    r = np.array([float(x["r"]) for x in rows])
    kk = np.array([float(x["k"]) for x in rows])
    return r, kk, [mp.mpf(x["phi"]) for x in rows]


@pytest.mark.parametrize("law_name,kin", CASES[1:])
def test_certificate_bounds_true_error_reference_bounds_hold(law_name, kin):
    # the accurate method's stated bound holds on the whole mpmath table (Wu planar: 3.2e-12
    # at r = 5, k = 5, where the certificate used to be 1.4e-13)
    r, k, ref = _table(law_name, kin)
    law = _law(law_name, 1.0)
    got = np.asarray(quadrature_phi_prime(r, k, law, kin, METHOD_NODES[kin]))
    err = max(_rel(g, x) for g, x in zip(got, ref, strict=True))
    assert err <= REFERENCE_ERRORS[("known", kin)], err


def test_certificate_bounds_true_error_exact_bound_holds():
    r = [0.0, 0.3, 2.0, 50.0]
    for k in (0.1, 2.5, 100.0):
        got = np.asarray(phi_prime_exact(np.array(r), k))
        refs = [mp_rigid_planar(x, k, dps=30, derivatives=False)[0] for x in r]
        err = max(_rel(g, x) for g, x in zip(got, refs, strict=True))
        assert err <= REFERENCE_ERRORS[("exact", "planar")], (k, err)


@pytest.mark.parametrize("law_name,kin", CASES)
def test_certificate_bounds_true_error_every_law_and_kinematics(law_name, kin):
    # bench printed "wall model wu planar rtol=1e-10 (21x12, certified 1.4e-13)" with an error
    # of 1.6e-12 against the mpmath table: the certificate now includes the reference's error
    k = 5.0
    model = wall_model(_law(law_name, k), kinematics=kin, rtol=1e-10)
    cert = float(model.max_rel_error)
    assert REFERENCE_ERRORS[(_kind(law_name, kin), kin)] <= cert <= 1e-10
    if (law_name, kin) == ("rigid", "planar"):
        r = np.array([0.0, 0.3, 2.0, 5.0, 40.0])
        ref = [mp_rigid_planar(x, k, dps=30, derivatives=False)[0] for x in r]
    else:
        r, _, ref = _table(law_name, kin, k)
    err = max(_rel(g, x) for g, x in zip(np.asarray(model(r)), ref, strict=True))
    assert err <= cert, (err, cert)


# ---------------------------------------------------------------------------------------------
# Issue 24, item 4: the default rtol follows the dtype

_DEFAULT_SCRIPT = """
import json, jaxbc, numpy as np
out = {}
for name, kin in %r:
    law = {"rigid": jaxbc.RigidBody, "wu": jaxbc.WuEtAl}[name](%r, 1.0)
    m = jaxbc.wall_model(law, kinematics=kin)
    r = np.array(%r, np.float32)
    out[name + " " + kin] = [m.rtol, str(m.coef.dtype), float(m.max_rel_error),
                             [float(x) for x in m(r)], float(law.k)]
print(json.dumps(out))
"""


def test_default_rtol_follows_dtype_float32_without_x64():
    # `jaxbc.wall_model(jaxbc.RigidBody(0.3, 0.9))` without x64 raised "rtol=1e-10 is below
    # the floor 2e-06": JAX's default float is float32 there, and so is the default rtol
    k = 2.5
    r = [0.0, 0.3, 1.0, 5.0]
    src = _DEFAULT_SCRIPT % (CASES, k / 7.0, r)
    env = {key: v for key, v in os.environ.items() if key != "JAX_ENABLE_X64"}
    env["PYTHONPATH"] = str(ROOT)
    res = subprocess.run([sys.executable, "-c", src], capture_output=True, text=True, env=env,
                         cwd=ROOT, timeout=600)  # fmt: skip
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    for law_name, kin in CASES:
        rtol, dtype, cert, got, k32 = out[f"{law_name} {kin}"]
        assert dtype == "float32" and rtol == DEFAULT_RTOL["float32"]
        assert 0 < cert <= rtol
        if (law_name, kin) == ("rigid", "planar"):
            ref = [mp_rigid_planar(x, k, dps=20, derivatives=False)[0] for x in r]
        else:
            rows = {float(x): p for x, _, p in zip(*_table(law_name, kin, k), strict=True)}
            ref = [rows[x] for x in r]
        # the float32 law's k is 2.5 to rounding; (k/phi') dphi'/dk <= 1 bounds the shift
        shift = abs(k32 / k - 1.0)
        err = max(_rel(g, x) for g, x in zip(got, ref, strict=True))
        assert err <= cert + shift + 2**-24, (law_name, kin, err, cert)


def test_default_rtol_follows_dtype_float64():
    model = wall_model(_law("rigid", 2.5))
    assert model.rtol == DEFAULT_RTOL["float64"] == 1e-10 and model.coef.dtype == np.float64
    m32 = wall_model(_law("rigid", 2.5, dtype=np.float32))
    assert m32.rtol == DEFAULT_RTOL["float32"] and m32.coef.dtype == np.float32


# ---------------------------------------------------------------------------------------------
# Issue 24, item 3: scene --rtol below every method's floor


@pytest.mark.parametrize("law_name,kin", CASES)
def test_scene_rtol_below_floor_no_method_meets(law_name, kin):
    # `scene --rtol 1e-16` called exact a match ("the reference itself", error 0.00e+00)
    # although exact is 4.4e-16 from mpmath: every error now includes the reference's bound
    out = scene(law_name, kinematics=kin, mu=0.3, e_w=0.9, rtol=1e-16, n_points=64, repeats=1)
    floor = REFERENCE_ERRORS[(_kind(law_name, kin), kin)]
    assert out["floor"] == floor and out["below_floor"] and out["chosen"] is None
    for c in out["candidates"]:
        assert not c["meets"], c
        assert c["reason"] or c["max_rel_error"] >= floor, c
    assert "below the measured floor" in render(out)


def test_scene_rtol_below_floor_command_line():
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    res = subprocess.run(
        [sys.executable, "-m", "jaxbc", "scene", "--mu", "0.3", "--e-w", "0.9", "--rtol", "1e-16"],
        capture_output=True, text=True, env=env, cwd=ROOT, timeout=600,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert "below the measured floor 1e-15" in res.stdout, res.stdout
    assert "chosen (*): none meets rtol" in res.stdout
    exact = next(line for line in res.stdout.splitlines() if line.lstrip(" *").startswith("exact"))
    assert "0.00e+00" not in exact and "1.00e-15" in exact, exact
    assert math.isfinite(float(exact.split()[1]))
