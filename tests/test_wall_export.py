"""Exported wall models (Fortran 90 and C) compiled and compared with jaxbc."""

from __future__ import annotations

import subprocess

import jax.numpy as jnp
import numpy as np
import pytest

from jaxbc import wall_model
from jaxbc._src.fitting.wall_export import wall_c, wall_fortran
from jaxbc.collision import RigidBody, WuEtAl

C_MAIN = r"""
#include <stdio.h>
double jaxbc_phip(double uslip, double g_theta);
int main(void) {
    double u, th;
    while (scanf("%lf %lf", &u, &th) == 2) printf("%.17e\n", jaxbc_phip(u, th));
    return 0;
}
"""

F_MAIN = """
program main
  use jaxbc_wall, only: jaxbc_phip
  implicit none
  double precision :: u, th
  integer :: ios
  do
    read (*, *, iostat=ios) u, th
    if (ios /= 0) exit
    write (*, '(es25.17)') jaxbc_phip(u, th)
  end do
end program main
"""


@pytest.fixture(scope="module")
def model():
    return wall_model(WuEtAl(0.35, 0.85), rtol=1e-10)


def _points():
    rng = np.random.default_rng(3)
    u = rng.uniform(-4.0, 4.0, 1000) * 10.0 ** rng.uniform(-3, 2, 1000)
    th = 10.0 ** rng.uniform(-4, 1, 1000)
    u[:3], th[:3] = 0.0, 0.5
    u[3:6], th[3:6] = (0.0, 1.3, -2.0), 0.0  # theta = 0 limits
    return u, th


def _expected(model, u, th):
    pos = th > 0
    r = np.where(pos, u / np.sqrt(3.0 * np.where(pos, th, 1.0)), np.where(u == 0, 0.0, np.inf))
    return np.asarray(model(jnp.asarray(r)))


def _run(exe, u, th):
    inp = "\n".join(f"{float(a)!r} {float(b)!r}" for a, b in zip(u, th, strict=True)) + "\n"
    out = subprocess.run([exe], input=inp, capture_output=True, text=True, check=True).stdout
    return np.array([float(x) for x in out.split()])


def _check(model, got, u, th):
    want = _expected(model, u, th)
    assert got.shape == want.shape
    assert np.array_equal(got == 0, want == 0)
    nz = want != 0
    err = np.max(np.abs(got[nz] / want[nz] - 1.0), initial=0.0)
    assert err <= max(float(model.max_rel_error), 1e-14)
    assert got[3] == pytest.approx(want[0], rel=1e-15) and got[4] == 0.0 and got[5] == 0.0


def test_header_records_the_wall(model):
    for src in (wall_c(model), wall_fortran(model)):
        head = src[:1200]
        for word in ("wu", "planar", "mu = 0.35", "e_w = 0.85", "rtol = 1e-10", "certified"):
            assert word in head


WARN = ["-Wall", "-Wextra", "-Werror"]


def _compile(cmd, cwd):
    """Compile with every warning an error; the compiler's output is the failure message."""
    res = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    assert res.returncode == 0 and not res.stderr.strip(), res.stderr


def _models():
    """Walls across the range: another law, kinematics, size and tolerance each."""
    return [
        wall_model(RigidBody(0.3, 0.9), rtol=1e-13),
        wall_model(RigidBody(600.0, 0.9), kinematics="full", rtol=1e-6),
        wall_model(RigidBody(0.0, 0.9), rtol=1e-10),  # k = 0: phi' = 0 exactly
    ]


def test_c_export(model, tmp_path):
    (tmp_path / "main.c").write_text(C_MAIN)
    for i, m in enumerate([model, *_models()]):
        (tmp_path / "wall.c").write_text(wall_c(m))
        exe = str(tmp_path / f"wall_c{i}")
        _compile(["gcc", "-O2", "-std=c99", *WARN, "-o", exe, "wall.c", "main.c", "-lm"], tmp_path)
        u, th = _points()
        _check(m, _run(exe, u, th), u, th)
        nan = _run(exe, np.array([1.0, np.nan]), np.array([-1.0, 1.0]))
        assert np.all(np.isnan(nan))


def test_fortran_export(model, tmp_path):
    (tmp_path / "main.f90").write_text(F_MAIN)
    for i, m in enumerate([model, *_models()]):
        (tmp_path / "wall.f90").write_text(wall_fortran(m))
        exe = str(tmp_path / f"wall_f{i}")
        _compile(
            ["gfortran", "-O2", "-std=f2003", *WARN, "-o", exe, "wall.f90", "main.f90"], tmp_path
        )
        u, th = _points()
        _check(m, _run(exe, u, th), u, th)
        nan = _run(exe, np.array([1.0, np.nan]), np.array([-1.0, 1.0]))
        assert np.all(np.isnan(nan))


def test_fortran_export_no_uninitialized_warning(model, tmp_path):
    """Issue 17: gfortran -Wall warned "'c[0]' may be used uninitialized" (a local copy of the
    piece's coefficients chosen by a select case without a default). Checked at -O0 and -O3 too,
    where the flow analysis behind that warning differs."""
    (tmp_path / "wall.f90").write_text(wall_fortran(model))
    for opt in ("-O0", "-O3"):
        _compile(["gfortran", opt, "-std=f2003", *WARN, "-c", "wall.f90"], tmp_path)


def test_eq44_and_surrogate_sources_compile_clean(tmp_path):
    """Issue 17: every exported source, not only the wall model's, compiles under
    -Wall -Wextra -Werror (C99 with <math.h>, Fortran 2003 inside a module)."""
    from jaxbc._src.fitting.export import eq44_c, eq44_fortran, surrogate_c, surrogate_fortran
    from jaxbc.surrogate import load_surrogate

    for law in ("rigid", "wu"):
        p = load_surrogate(law)["params"]
        c_src = "#include <math.h>\n" + surrogate_c(p, law=law) + eq44_c()
        (tmp_path / "s.c").write_text(c_src)
        _compile(["gcc", "-std=c99", *WARN, "-c", "s.c"], tmp_path)
        f_src = "module m\n  implicit none\ncontains\n" + surrogate_fortran(p, law=law)
        (tmp_path / "s.f90").write_text(f_src + eq44_fortran() + "end module m\n")
        _compile(["gfortran", "-std=f2003", *WARN, "-c", "s.f90"], tmp_path)


def test_to_json_writes_arrays_scalars_and_tuples_and_refuses_other_objects():
    # read back by the json module: the numbers as written
    import json

    from jaxbc.export import to_json

    record = {
        "np": np.array([[1.5, -2.0]]),
        "jax": jnp.arange(3.0),
        "scalars": (np.float32(0.25), np.int64(7)),
        "nested": {"inf": float("inf")},
    }
    back = json.loads(to_json(record))
    assert back == {
        "np": [[1.5, -2.0]],
        "jax": [0.0, 1.0, 2.0],
        "scalars": [0.25, 7],
        "nested": {"inf": float("inf")},
    }
    with pytest.raises(TypeError, match="to_json cannot write a"):
        to_json({"obj": object()})
    with pytest.raises(TypeError, match="to_json cannot write a set"):
        to_json({"set": {1.0}})
