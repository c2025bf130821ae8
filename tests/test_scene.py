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

from jaxbc.apps.cli import main
from jaxbc.apps.scene import render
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


def test_scene_bad_argument_end_to_end():
    # every bad value is in tests/test_cli.py's suite (in process); this one as a user runs it
    err = one_error_line(run_cli("scene", "--mu", "0.3", "--e-w", "1.5"))
    assert err == "python -m jaxbc scene: error: argument --e-w: must lie in [0, 1]; got 1.5"


def test_scene_and_export_help(capsys):
    for cmd in ("scene", "export"):
        assert main([cmd, "--help"]) == 0
        out = capsys.readouterr().out
        assert "--kinematics" in out and "--rtol" in out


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


def _scene_in_process(capsys, *args):
    assert main(["scene", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_scene_frictionless_wall_mu_0(capsys):
    # issue 15 defect 16: every row showed "max rel. error 1.00e+00", nothing chosen. With
    # mu = 0 (k = 0) no tangential impulse reaches the wall: phi' = 0 for every r (Eq. 39),
    # so an error is the absolute value a method returns, and the exact methods give 0.
    out = _scene_in_process(capsys, "--mu", "0", "--e-w", "0.9")
    assert out["k"] == 0 and out["error"].startswith("absolute")
    measured = [c for c in out["candidates"] if c["reason"] is None]
    assert {c["method"].split(" (")[0] for c in measured} >= {"exact", "quadrature", "wall model"}
    for c in measured:
        assert c["max_rel_error"] == 0 and c["meets"], c
    assert out["chosen"] is not None
    text = render(out)  # what the command prints without --json
    assert "frictionless" in text and "1.00e+00" not in text and "none meets" not in text


def test_scene_huge_friction_mu_1e300(capsys):
    # issue 15 defect 16: `--mu 1e300` said "reaches only nan". k = 6.65e300 is a valid wall
    # (all non-sliding but at huge r); a candidate the library cannot build there is listed
    # with a plain reason, every measured error is finite, and an accurate method is chosen.
    out = _scene_in_process(capsys, "--mu", "1e300", "--e-w", "0.9")
    for c in out["candidates"]:
        assert "nan" not in (c["reason"] or ""), c
        assert c["reason"] or math.isfinite(c["max_rel_error"]), c
    assert out["chosen"] is not None


def test_scene_and_export_report_the_same_certified_error(tmp_path, capsys):
    # issue 17: scene said 5.51e-14 and export 5.62e-14 for the same wall. Same wall model;
    # scene measured it on its own 501-point grid, export reports the build's certified error
    # on the model's denser check grid (10 points per term and piece). The scene now reports
    # the larger of the two: the one export reports unless its grid finds worse.
    out = _scene_in_process(capsys, "--mu", "0.3", "--e-w", "0.9", "--rtol", "1e-10")
    model = next(c for c in out["candidates"] if c["method"].startswith("wall model"))
    assert main(["export", "--mu", "0.3", "--e-w", "0.9", "--c", str(tmp_path / "w.c"),
                 "--json"]) == 0  # fmt: skip
    certified = json.loads(capsys.readouterr().out)["certified_max_rel_error"]
    assert model["certified_max_rel_error"] == certified
    assert model["max_rel_error"] >= certified and f"{certified:.3g}" in model["note"]
    assert model["max_rel_error"] <= 1e-10


def test_export_rtol_below_the_floor_is_one_line(tmp_path):
    # a wall model the library declines for this rtol: the arguments ask for it (status 2)
    err = one_error_line(
        run_cli("export", "--mu", "0.3", "--e-w", "0.9", "--rtol", "1e-17", "--c", tmp_path / "w.c")
    )
    assert err.startswith("python -m jaxbc export: error: --rtol 1e-17") and "floor" in err
    assert not (tmp_path / "w.c").exists()


def test_export_huge_friction_writes_or_refuses_in_one_line(tmp_path, capsys):
    # issue 15 defect 16's wall through export: a certified model (finite error <= rtol) or
    # the library's refusal as one line naming the wall, never a NaN model or a traceback
    out = tmp_path / "w.c"
    status = main(["export", "--mu", "1e300", "--e-w", "0.9", "--c", str(out), "--json"])
    cap = capsys.readouterr()
    if status == 0:
        assert 0 <= json.loads(cap.out)["certified_max_rel_error"] <= 1e-10
    else:
        err = cap.err.strip()
        assert status == 2 and len(err.splitlines()) == 1 and "k = 6.65e+300" in err, err
        assert not out.exists()


def test_scene_huge_friction_reason_is_plain_text(capsys):
    # issue 24: the wall model's reason printed the law's Python repr (RigidBody(mu=Array(...)))
    out = _scene_in_process(capsys, "--mu", "1e300", "--e-w", "0.9")
    model = next(c for c in out["candidates"] if c["method"].startswith("wall model"))
    assert model["reason"] == (
        "k = 6.65e+300 is outside [0, 10000], the walls a wall model is built for"
    )
    assert out["k"] == 3.5 * 1e300 * 1.9  # JSON keeps the number whole
    text = render(out)
    assert "Array(" not in text and "RigidBody(" not in text


def test_scene_json_numbers_whole_and_text_rounded(capsys):
    # k = 3.5 * 0.3 * 1.9 is 1.9949999999999999 in binary: a number in JSON, 1.995 in text
    out = _scene_in_process(capsys, "--mu", "0.3", "--e-w", "0.9", "--rtol", "1e-3")
    assert out["k"] == 3.5 * 0.3 * 1.9
    words = [c[key] or "" for c in out["candidates"] for key in ("reason", "note")]
    assert not any("99999" in w for w in [*words, render(out)]), words
    assert "(k = 1.995)" in render(out)
