"""``python -m jaxbc scene`` and ``export`` end to end, as a user runs them.

The errors the scene reports are checked against the shipped mpmath table
(jaxbc/data/law_reference.json, scripts/make_law_reference.py) and the exact closed form's
mpmath evaluation (tests/reference/rigid_planar.py), not against the library.
"""

import json
import math
import shutil
import subprocess

import numpy as np
import pytest

from tests.reference.rigid_planar import phi_prime as mp_rigid
from tests.test_cli import ROOT, one_error_line, run_cli


def _scene(*args):
    res = run_cli("scene", *args, "--json")
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout)


def test_scene_rigid_planar_picks_the_cheapest_that_meets():
    out = _scene("--law", "rigid", "--mu", "0.3", "--e-w", "0.9", "--rtol", "1e-3")
    assert set(out) >= {"chosen", "candidates"}
    cands = {c["method"].split(" (")[0]: c for c in out["candidates"]}
    assert set(cands) == {"fit", "surrogate", "wall model", "exact", "quadrature"}
    for c in out["candidates"]:
        assert set(c) >= {"method", "max_rel_error", "values_per_s", "meets"}
    # Eq. 43 misses 1e-3 for this wall: at its branch point r_b it is off by more than 1e-2
    # from the integral definition (mpmath)
    k = 3.5 * 0.3 * 1.9
    phi0 = 2 * math.atan(k) / (7 * math.pi)  # Eq. 43 with the exact phi'(0, k) as phi0
    r_b = 4 * k / (7 * math.sqrt(6 * math.pi) * phi0)
    eq43 = phi0 / 2  # Eq. 43's value at its branch point
    assert abs(eq43 / float(mp_rigid(r_b, k, dps=20)[0]) - 1) > 1e-2
    assert cands["fit"]["meets"] is False and cands["fit"]["max_rel_error"] > 1e-2
    assert cands["surrogate"]["meets"] and cands["wall model"]["meets"]
    meeting = [c for c in out["candidates"] if c["meets"]]
    best = max(meeting, key=lambda c: c["values_per_s"])
    assert out["chosen"] == best["method"]


def test_scene_wu_full_lists_what_does_not_apply_and_chooses_the_wall_model():
    out = _scene(
        "--law", "wu", "--kinematics", "full", "--mu", "0.3", "--e-w", "0.9", "--rtol", "1e-10"
    )
    cands = {c["method"].split(" (")[0]: c for c in out["candidates"]}
    for name in ("fit", "surrogate", "exact"):
        assert cands[name]["reason"] and cands[name]["max_rel_error"] is None
    # the default 24-node quadrature is 2.4e-10 off for the full kinematics (mpmath table)
    assert not cands["quadrature"]["meets"] and cands["quadrature"]["max_rel_error"] > 1e-10
    assert cands["wall model"]["meets"] and out["chosen"].startswith("wall model")


@pytest.mark.parametrize(
    "args,name",
    [
        (["--mu", "-0.3", "--e-w", "0.9"], "mu"),
        (["--mu", "0.3", "--e-w", "1.5"], "e_w"),
        (["--mu", "0.3", "--e-w", "0.9", "--rtol", "0"], "--rtol"),
        (["--mu", "0.3", "--e-w", "0.9", "--law", "soft"], "--law: invalid choice"),
        (["--mu", "0.3", "--e-w", "0.9", "--kinematics", "3d"], "--kinematics: invalid choice"),
    ],
)
def test_scene_bad_arguments(args, name):
    assert name in one_error_line(run_cli("scene", *args))


def test_scene_and_export_help():
    for cmd in ("scene", "export"):
        res = run_cli(cmd, "--help")
        assert res.returncode == 0 and "--kinematics" in res.stdout and "--rtol" in res.stdout


def test_export_writes_fortran_and_c_that_compile_and_agree_with_mpmath(tmp_path):
    # a wall with k = 2.5 (mu = 2.5/7, e_w = 1), a k of the mpmath table
    mu = repr(2.5 / 7)
    f90, c = tmp_path / "wall.f90", tmp_path / "wall.c"
    res = run_cli(
        "export", "--law", "wu", "--mu", mu, "--e-w", "1", "--fortran", f90, "--c", c, "--json"
    )
    assert res.returncode == 0, res.stderr
    info = json.loads(res.stdout)
    assert info["certified_max_rel_error"] < 1e-10
    for text in (f90.read_text(), c.read_text()):
        assert "wu" in text and "planar" in text and "e_w = 1.0" in text
    table = json.loads((ROOT / "jaxbc" / "data" / "law_reference.json").read_text())
    rows = [
        (float(x["r"]), float(x["phi"]))
        for x in table["values"]
        if (x["law"], x["kinematics"], x["k"]) == ("wu", "planar", "2.5")
    ]
    theta = 0.01  # phi'(r) with r = u/sqrt(3 theta)
    driver = tmp_path / "main.c"
    driver.write_text(
        "#include <stdio.h>\ndouble jaxbc_phip(double, double);\nint main(void) {\n"
        + "".join(
            f'  printf("%.17g\\n", jaxbc_phip({r * math.sqrt(3 * theta)!r}, {theta!r}));\n'
            for r, _ in rows
        )
        + "  return 0;\n}\n"
    )
    gcc, gfortran = shutil.which("gcc"), shutil.which("gfortran")
    assert gcc and gfortran, "gcc and gfortran are required (.ci/run installs them)"
    exe = tmp_path / "a.out"
    subprocess.run([gcc, "-O2", str(c), str(driver), "-lm", "-o", str(exe)], check=True)
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    got = np.array([float(v) for v in out.split()])
    ref = np.array([p for _, p in rows])
    assert len(ref) == 7 and np.max(np.abs(got / ref - 1)) < 1e-10
    # cwd: gfortran writes the module file (jaxbc_wall.mod) into the working directory
    subprocess.run([gfortran, "-c", str(f90), "-o", str(tmp_path / "w.o")], check=True,
                   cwd=tmp_path)  # fmt: skip


def test_export_needs_an_output_and_checks_paths_first():
    assert "--fortran" in one_error_line(
        run_cli("export", "--law", "rigid", "--mu", "0.3", "--e-w", "0.9")
    )
    err = one_error_line(
        run_cli("export", "--mu", "0.3", "--e-w", "0.9", "--c", "/nonexistent/dir/w.c")
    )
    assert "does not exist" in err
