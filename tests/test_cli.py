"""python -m jaxbc: every command end to end (subprocess), its help, its bad arguments.

References are independent of the implementation: ``phi'(0, k) = 2 atan(k)/(7 pi)`` for the
rigid body (docs/model.md), an mpmath evaluation of the integral definition for the Wu law
(checked against jaxbc/data/law_reference.json), and the C/Fortran snippets compiled by
gcc/gfortran against jaxbc's own values (that is what they must reproduce).
"""

import functools
import io
import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from jaxbc import effective_specularity, specularity
from jaxbc.apps.cli import main
from jaxbc.export import eq44_c, eq44_fortran, mfix_phip0, surrogate_c, surrogate_fortran
from jaxbc.surrogate import load_surrogate
from tests.compile_count import without_compilation_cache

ROOT = Path(__file__).parents[1]
LAW_REF = json.loads((ROOT / "jaxbc" / "data" / "law_reference.json").read_text())
#: ``python -c BLOCKED m1,m2 ARGS...``: python -m jaxbc ARGS with the modules m1, m2 unimportable
BLOCKED = (
    "import runpy, sys\n"
    "for m in filter(None, sys.argv.pop(1).split(',')):\n"
    "    sys.modules[m] = None\n"
    "import jaxbc\n"
    "want = sys.argv.pop(1)\n"
    "assert want == '-' or jaxbc.__file__.startswith(want), (jaxbc.__file__, want)\n"
    "runpy.run_module('jaxbc', run_name='__main__', alter_sys=True)\n"
)


def run_cli(*args, blocked=(), pythonpath=ROOT, expect_root="-", cwd=ROOT, timeout=300):
    """``python -m jaxbc ARGS`` in a new process, as a user runs it."""
    env = {**os.environ, "PYTHONPATH": str(pythonpath), "JAX_PLATFORMS": "cpu"}
    if args[:1] == ("bench",):  # it times compilation: no persistent cache (tests/conftest.py)
        env = without_compilation_cache(env)
    cmd = [sys.executable, "-c", BLOCKED, ",".join(blocked), str(expect_root), *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, env=env, timeout=timeout)


def run_table_module(*args):
    """``python -m jaxbc.table ARGS`` in a new process."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "JAX_PLATFORMS": "cpu"}
    cmd = [sys.executable, "-m", "jaxbc.table", *args]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT)


def one_error_line(res):
    err = res.stderr.strip()
    assert res.returncode == 2, (res.returncode, res.stdout, res.stderr)
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err


@functools.cache
def wu_phi0_planar_mpmath(k, nu=0.3, dps=18):
    """Wu's ``phi'(0, k)``, planar: ``(2/7) int_0^inf N(t) dM/dv|_{v=0}(k t) dt`` in mpmath.

    ``M(v, a) = E[a g(7|w|/a) sign(w)]``, ``w ~ N(v, 1)``, so ``dM/dv|_0 = 2 int_0^inf a
    g(7w/a) w N(w) dw`` with ``g = -0.0074 psi^3 + 0.0563 psi^2 + 0.094 psi`` below ``psi_crit =
    (7 kappa - 1)/kappa``, ``kappa = 2(1-nu)/(2-nu)``, and 1 beyond: truncated Gaussian moments
    ``int_0^b w^n N(w) dw = 2^((n-1)/2) gamma((n+1)/2, b^2/2) / sqrt(2 pi)``.
    """
    import mpmath as mp

    with mp.workdps(dps):
        k, nu = mp.mpf(k), mp.mpf(nu)
        kappa = 2 * (1 - nu) / (2 - nu)
        psi_c = (7 * kappa - 1) / kappa
        c = {1: mp.mpf("0.094"), 2: mp.mpf("0.0563"), 3: mp.mpf("-0.0074")}
        pdf = lambda x: mp.exp(-x * x / 2) / mp.sqrt(2 * mp.pi)

        def moment(n, b):
            return (
                2 ** (mp.mpf(n - 1) / 2)
                * mp.gammainc(mp.mpf(n + 1) / 2, 0, b * b / 2)
                / (mp.sqrt(2 * mp.pi))
            )

        def dm_dv(a):
            if a == 0:
                return mp.mpf(0)
            b = a * psi_c / 7  # w where psi = 7 w / a reaches psi_crit
            poly = sum(c[j] * 7**j * a ** (1 - j) * moment(j + 1, b) for j in (1, 2, 3))
            return 2 * (poly + a * pdf(b))

        return float(2 / mp.mpf(7) * mp.quad(lambda t: pdf(t) * dm_dv(k * t), [0, 1, 4, mp.inf]))


def test_wu_mpmath_reference_matches_the_shipped_table():
    # the table integrates in the other order (scripts/make_law_reference.py): checks the above
    rows = [
        x
        for x in LAW_REF["values"]
        if x["law"] == "wu" and x["kinematics"] == "planar" and float(x["r"]) == 0
    ]
    for row in rows[2:4]:  # k = 1, 2.5
        assert wu_phi0_planar_mpmath(row["k"]) == pytest.approx(float(row["phi"]), rel=1e-13)


def test_phi_json(capsys):
    assert (
        main(["phi", "--slip", "0.5", "--theta", "0.1", "--mu", "0.3", "--e-w", "0.9", "--json"])
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    k = 3.5 * 0.3 * 1.9
    assert out["phi_prime"] == pytest.approx(float(effective_specularity(0.5 / np.sqrt(0.3), k)))
    assert out["phi"] == pytest.approx(out["phi_prime"])


def test_phi_with_spin_and_method(capsys):
    args = [
        "phi",
        "--slip",
        "0.5",
        "--theta",
        "0.1",
        "--mu",
        "0.3",
        "--e-w",
        "0.9",
        "--d-p",
        "1e-3",
        "--dudn",
        "100",
        "--method",
        "fit",
        "--json",
    ]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    ref = specularity(0.5, 0.1, mu=0.3, e_w=0.9, d_p=1e-3, dudn=100.0, method="fit")
    assert out["phi"] == pytest.approx(float(ref))


def test_refit_eq44_only_writes_files(tmp_path, capsys):
    args = [
        "refit",
        "--no-surrogate",
        "--quiet",
        "--json-file",
        str(tmp_path / "c.json"),
        "--c",
        str(tmp_path / "c.c"),
        "--fortran",
        str(tmp_path / "c.f90"),
        "--mu",
        "0.3",
        "--e-w",
        "0.9",
    ]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "paper" in out and "refit" in out and "vs exact" in out
    phip0 = float(re.search(r"PHIP0 = (\S+)", out).group(1))
    assert phip0 == pytest.approx(2 * math.atan(1.995) / (7 * math.pi), rel=1e-9)
    data = json.loads((tmp_path / "c.json").read_text())
    assert len(data["eq44"]["refit"]) == 7
    c_src, f_src = (tmp_path / "c.c").read_text(), (tmp_path / "c.f90").read_text()
    assert "jaxbc_phip0" in c_src and "jaxbc_phip0" in f_src
    for src in (c_src, f_src):
        assert "law = rigid" in src and "kinematics = planar" in src
        assert "reference = exact" in src


def test_refit_wu_end_to_end(tmp_path):
    files = {"json": tmp_path / "w.json", "c": tmp_path / "w.c", "fortran": tmp_path / "w.f90"}
    args = ["refit", "--law", "wu", "--no-surrogate", "--mu", "0.3", "--e-w", "0.9", "--quiet"]
    for opt, path in files.items():
        args += [f"--{'json-file' if opt == 'json' else opt}", path]
    res = run_cli(*args)
    assert res.returncode == 0, res.stderr
    # Wu's phi'(0, k) at k = 3.5 * 0.3 * 1.9, not the rigid body's 2 atan(k)/(7 pi) = 0.100599
    phip0 = float(re.search(r"PHIP0 = (\S+)", res.stdout).group(1))
    ref = wu_phi0_planar_mpmath(3.5 * 0.3 * 1.9)
    assert ref == pytest.approx(0.11834, abs=1e-5)
    assert phip0 == pytest.approx(ref, rel=1e-9)
    assert "vs quadrature" in res.stdout and "vs exact" not in res.stdout
    for opt in ("c", "fortran"):
        src = files[opt].read_text()
        assert "law = wu" in src and "kinematics = planar" in src, src
        assert "reference = quadrature" in src and "exact" not in src, src
    # the written files compile as they are
    for cmd in (["gcc", "-std=c99", "-Wall", "-Werror"], ["gfortran", "-std=f2008", "-Wall"]):
        if shutil.which(cmd[0]):  # test_fortran_snippets_compile_and_reproduce fails without it
            path = files["c" if cmd[0] == "gcc" else "fortran"]
            subprocess.run([*cmd, "-c", path, "-o", tmp_path / "x.o"], check=True)
    out = json.loads(files["json"].read_text())
    assert out["mfix"].startswith("PHIP0 = ")
    paper, refit = out["eq44_errors"]["paper"], out["eq44_errors"]["refit"]
    # the paper's coefficients miss Wu's phi'_0 by 17%; the refit by under 1%
    assert paper["phi0_max_rel"] > 0.15 and refit["phi0_max_rel"] < 0.01


def test_refit_bad_output_path_end_to_end():
    err = one_error_line(run_cli("refit", "--c", "/nonexistent/dir/x.c"))
    assert err.startswith("python -m jaxbc refit: error:") and "/nonexistent/dir" in err


def test_module_entry_point():
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "jaxbc",
            "phi",
            "--slip",
            "1",
            "--theta",
            "1",
            "--mu",
            "0.2",
            "--e-w",
            "0.9",
        ],
        capture_output=True,
        text=True,
        cwd=Path(__file__).parents[1],
    )
    assert res.returncode == 0 and "phi' =" in res.stdout


C_MAIN = r"""
#include <math.h>
#include <stdio.h>
%s
int main(void) {
    int n;
    double r, k;
    if (scanf("%%d", &n) != 1) return 1;
    for (int i = 0; i < n; ++i) {
        if (scanf("%%lf %%lf", &r, &k) != 2) return 1;
        printf("%%.17g %%.17g\n", jaxbc_phip(r, k), jaxbc_phip0(k));
    }
    return 0;
}
"""


def _compiled_values(exe, R, K):
    stdin = f"{R.size}\n" + "".join(
        f"{float(a)!r} {float(b)!r}\n" for a, b in zip(R, K, strict=True)
    )
    res = subprocess.run([str(exe)], input=stdin, capture_output=True, text=True, check=True)
    got = np.array(res.stdout.split(), dtype=float).reshape(-1, 2)
    assert got.shape == (R.size, 2) and R.size >= 1000
    return got[:, 0], got[:, 1]


def _check_against_jaxbc(law, coeffs, R, K, phip, phip0):
    from jaxbc.correlations import phi0_eq44
    from jaxbc.surrogate import surrogate_phi_prime

    # the function method="surrogate" evaluates, here also beyond its stated range of k
    sur = np.asarray(surrogate_phi_prime(R, K, load_surrogate(law)["params"]))
    inside = K <= 10
    ref = np.asarray(effective_specularity(R[inside], K[inside], law=law, method="surrogate"))
    np.testing.assert_allclose(sur[inside], ref, rtol=1e-14, atol=0)  # jit: a few ulp
    np.testing.assert_allclose(phip, sur, rtol=1e-13, atol=0)
    np.testing.assert_allclose(phip0, np.asarray(phi0_eq44(K, coeffs)), rtol=1e-13, atol=0)


#: any coefficient set exports (a refit's); Eq. 44's own is the default
COEFFS = (1e-3, 0.1, -0.04, 0.009, -0.0012, 8e-5, -2e-6)


@pytest.mark.parametrize("law", ["rigid", "wu"])
def test_c_snippets_compile_and_reproduce(law, tmp_path):
    assert shutil.which("gcc"), "gcc is needed to check the exported C (.ci/run installs it)"
    p = load_surrogate(law)["params"]
    src = C_MAIN % (surrogate_c(p, max_rel_error=5.3e-4) + eq44_c(COEFFS))
    (tmp_path / "s.c").write_text(src)
    subprocess.run(
        ["gcc", "-std=c99", "-Wall", "-Werror", "-O2", "s.c", "-o", "s", "-lm"],
        cwd=tmp_path,
        check=True,
    )
    R, K = _export_grid()
    _check_against_jaxbc(law, COEFFS, R, K, *_compiled_values(tmp_path / "s", R, K))


F_MAIN = """program check
  implicit none
  integer :: i, n
  double precision :: r, k
  read (*, *) n
  do i = 1, n
    read (*, *) r, k
    write (*, '(2es26.17e3)') jaxbc_phip(r, k), jaxbc_phip0(k)
  end do
contains
%s
end program check
"""


def _export_grid():
    """>= 1000 (r, k): r = 0, tiny, 1e-3 .. 1e4 and huge; k across Eq. 44's k = 0.2 switch."""
    r = np.concatenate([[0.0, 1e-12], np.logspace(-3, 4, 38), [1e9]])
    k = np.concatenate([[0.0, 1e-4, 0.2, np.nextafter(0.2, 1)], np.logspace(-3, 3, 26)])
    R, K = (a.ravel() for a in np.meshgrid(r, k, indexing="ij"))
    return R, K


@pytest.mark.parametrize("law", ["rigid", "wu"])
def test_fortran_snippets_compile_and_reproduce(law, tmp_path):
    gfortran = shutil.which("gfortran")
    assert gfortran, (
        "gfortran is needed to check the exported Fortran: apt-get install gfortran "
        "(.ci/run installs it)"
    )
    head = dict(law=law, kinematics="full", reference="quadrature", max_rel_error=7.156e-3)
    funcs = surrogate_fortran(load_surrogate(law)["params"], **head)  # long header comments
    # the range of k jaxbc states for method="surrogate" (Wu: k <= 10; rigid: none)
    assert ("<= k <= 10" in " ".join(funcs.split())) == (law == "wu")
    funcs += eq44_fortran(COEFFS, **head)
    assert "0 <= k <= 10" in " ".join(eq44_fortran(COEFFS, **head).replace("!", "").split())
    for line in funcs.splitlines():
        assert len(line) <= 132, line  # free form
    (tmp_path / "s.f90").write_text(F_MAIN % funcs)
    flags = ["-std=f2008", "-Wall", "-Werror", "-O2"]
    subprocess.run([gfortran, *flags, "s.f90", "-o", "s"], cwd=tmp_path, check=True)
    R, K = _export_grid()
    _check_against_jaxbc(law, COEFFS, R, K, *_compiled_values(tmp_path / "s", R, K))


def test_mfix_phip0():
    line = mfix_phip0(0.3, 0.9)
    val = float(line.split("=")[1].split("!")[0])
    assert val == pytest.approx(2 * np.arctan(1.995) / (7 * np.pi), rel=1e-9)
    with pytest.raises(ValueError, match="e_w"):
        mfix_phip0(0.3, 2.0)
    with pytest.raises(ValueError, match="law"):
        mfix_phip0(0.3, 0.9, law="steel")
    wu = float(mfix_phip0(0.3, 0.9, law="wu").split("=")[1].split("!")[0])
    assert wu == pytest.approx(wu_phi0_planar_mpmath(1.995), rel=1e-9)


def test_figures_written_as_png(tmp_path, capsys):
    out = tmp_path / "figs"
    assert main(["figures", "--png", str(out), "--only", "fig2", "fig3", "fig7", "--json"]) == 0
    files = json.loads(capsys.readouterr().out)["figures"]
    assert [Path(f).name for f in files] == ["fig2.png", "fig3.png", "fig7.png"]
    for f in files:
        assert Path(f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_figures_unknown_name_status_2(tmp_path, capsys):
    assert main(["figures", "--png", str(tmp_path), "--only", "fig99"]) == 2
    assert "fig99" in capsys.readouterr().err


def test_import_jaxbc_does_not_import_matplotlib():
    code = (
        "import sys, jaxbc, jaxbc.apps.figures; "
        "print(any(m.startswith('matplotlib') for m in sys.modules))"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip() == "False"


def test_phi_law_wu_is_not_the_rigid_body(capsys):
    args = ["phi", "--slip", "0.5", "--theta", "0.1", "--mu", "0.3", "--e-w", "0.9", "--json"]
    assert main([*args, "--law", "wu"]) == 0
    wu = json.loads(capsys.readouterr().out)["phi_prime"]
    assert main(args) == 0
    rigid = json.loads(capsys.readouterr().out)["phi_prime"]
    assert wu == pytest.approx(0.0998174, rel=1e-5)
    assert rigid == pytest.approx(0.0876802, rel=1e-5)


def test_phi_zero_slip_zero_temperature_end_to_end():
    res = run_cli("phi", "--slip", "0", "--theta", "0", "--mu", "0.3", "--e-w", "0.9", "--json")
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    k = 3.5 * 0.3 * 1.9
    phi0 = 2 * math.atan(k) / (7 * math.pi)  # phi'(0, k), docs/model.md
    assert out["r"] == 0 and out["k"] == pytest.approx(k, rel=1e-15)
    assert out["phi_prime"] == pytest.approx(phi0, rel=1e-13)
    assert out["phi"] == pytest.approx(phi0, rel=1e-13)


def test_phi_text_and_spin(capsys):
    # with spin phi = (u/u_sl) phi'(u/sqrt(3 Theta)), u = u_sl - d_p dudn/4 (Eq. 45-46)
    args = ["phi", "--slip", "0.5", "--theta", "0.12", "--mu", "0.3", "--e-w", "0.9"]
    assert main([*args, "--d-p", "1e-3", "--dudn", "400", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    u = 0.5 - 1e-3 * 400 / 4
    assert out["r"] == pytest.approx(u / math.sqrt(3 * 0.12), rel=1e-15)
    assert out["phi"] == pytest.approx(out["phi_prime"] * u / 0.5, rel=1e-14)
    assert main(args) == 0
    text = capsys.readouterr().out
    assert re.search(r"phi' = 0\.\d+", text) and re.search(r"phi  = 0\.\d+", text)


SUBCOMMANDS = ["phi", "refit", "bench", "figures", "table", "scene", "export"]


@pytest.mark.parametrize("sub", [None, *SUBCOMMANDS])
def test_help_of_every_command(sub, capsys):
    assert main([sub, "--help"] if sub else ["--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: python -m jaxbc") and "--help" in out
    if sub is None:
        assert all(name in out for name in SUBCOMMANDS)


def test_every_option_has_help_with_its_choices():
    import argparse

    from jaxbc.apps.cli import _parser
    from jaxbc.apps.figures import FIGURES

    parser = _parser()
    subs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert sorted(subs.choices) == sorted(SUBCOMMANDS)
    expected = {
        "--method": ["auto", "exact", "series", "fit", "quadrature", "surrogate"],
        "--law": ["rigid", "wu"],
        "--only": list(FIGURES),
    }
    seen = set()
    for name, sub in subs.choices.items():
        text = sub.format_help()
        for action in sub._actions:
            assert action.help and action.help != argparse.SUPPRESS, (name, action.dest)
            opt = action.option_strings[-1] if action.option_strings else action.dest
            if opt in expected:
                seen.add(opt)
                assert list(action.choices) == expected[opt], (name, opt)
                assert ", ".join(expected[opt]) in " ".join(text.split()), (name, opt, text)
    assert seen == set(expected)


def test_help_end_to_end():
    res = run_cli("refit", "--help")
    assert res.returncode == 0 and "--fortran" in res.stdout and not res.stderr


def test_figures_without_matplotlib_says_which_extra(tmp_path):
    res = run_cli("figures", "--png", tmp_path / "figs", blocked=["matplotlib"])
    err = one_error_line(res)
    assert "pip install 'jaxbc[notebooks]'" in err and "matplotlib" in err
    assert not (tmp_path / "figs").exists()


def test_table_command_and_module_agree():
    res = run_cli("table", "--json")
    assert res.returncode == 0, res.stderr

    def not_json(name):  # Infinity/NaN are not JSON: strict parsers (jq) reject them
        raise ValueError(f"table --json contains {name}")

    table = json.loads(res.stdout, parse_constant=not_json)
    assert table["methods"]["exact"]["k_range"] == [0.0, None]
    exact = table["methods"]["exact"]["values"]
    for r, k, v in zip(table["r"], table["k"], exact, strict=True):
        if r == 0:  # phi'(0, k) = 2 atan(k)/(7 pi)
            assert v == pytest.approx(2 * math.atan(k) / (7 * math.pi), rel=1e-14)
    from jaxbc.apps.table import render

    text = render(table)  # what python -m jaxbc table prints
    assert "max relative error against 40-digit quadrature" in text
    assert all(m in text for m in ("exact", "quadrature", "surrogate", "fit"))
    # python -m jaxbc.table is the same program (both run jaxbc.apps.table.execute)
    res = run_table_module("--help")
    assert res.returncode == 0 and res.stdout.startswith("usage: python -m jaxbc.table")
    import jaxbc.apps.table
    import jaxbc.table

    monkey = pytest.MonkeyPatch()
    with monkey.context() as m:  # both programs check their arguments, then run `execute`
        m.setattr(jaxbc.apps.table, "execute", lambda args: 7 if args.json else 8)
        assert jaxbc.table.main(["--json"]) == main(["table", "--json"]) == 7


# ---- the command-line suite (issue 15): bad values exit 2 with one line before any work

PHI = ["phi", "--slip", "0.5", "--theta", "0.01", "--mu", "0.3", "--e-w", "0.9"]
WALL = ["--mu", "0.3", "--e-w", "0.9"]
SPIN = ["--d-p", "1e-3", "--dudn", "50"]


def _phi(**over):
    """phi's argv with options replaced (`None` drops one)."""
    opts = {"slip": "0.5", "theta": "0.01", "mu": "0.3", "e_w": "0.9", **over}
    argv = ["phi"]
    for key, value in opts.items():
        if value is not None:
            argv += [f"--{key.replace('_', '-')}", str(value)]
    return argv


BAD = [
    # phi: negative, zero, NaN, inf, huge, non-numeric, unknown names, conflicts
    (_phi(theta="-1"), "--theta"),
    (_phi(theta="-1e-3"), "--theta: must lie in [0, inf)"),
    (_phi(mu="-0.3"), "--mu"),
    (_phi(mu="-5e1"), "--mu: must lie in [0, inf)"),
    (_phi(e_w="1.5"), "--e-w"),
    (_phi(slip="nan"), "--slip: must be a finite number; got 'nan'"),
    (_phi(slip="-inf"), "--slip"),
    (_phi(theta="inf"), "--theta: must be a finite number in [0, inf); got 'inf'"),
    (_phi(mu="1e309"), "--mu"),  # overflows to inf as it is read
    (_phi(mu="1e308"), "overflow"),  # k = 3.5 mu (1 + e_w) overflows
    (_phi(slip="x"), "not a number"),
    (_phi(theta="0.1,2"), "not a number"),
    ([*_phi(), "--d-p", "0"], "--d-p"),
    ([*_phi(), "--d-p", "-1e-3", "--dudn", "5"], "--d-p"),
    ([*_phi(), "--d-p", "1e-3"], "--dudn"),
    ([*_phi(), "--dudn", "-5e1"], "--d-p"),
    ([*_phi(), "--d-p", "1e300", "--dudn", "1e300"], "overflow"),
    (_phi(theta="1e308"), "overflow"),
    ([*_phi(), "--rtol", "0"], "--rtol"),
    ([*_phi(), "--rtol", "2"], "--rtol"),
    ([*_phi(), "--law", "x"], "--law: invalid choice"),
    ([*_phi(), "--kinematics", "3d"], "--kinematics: invalid choice"),
    ([*_phi(), "--method", "no"], "--method: invalid choice"),
    ([*_phi(), "--law", "wu", "--method", "exact"], "--method exact"),
    ([*_phi(), "--kinematics", "full", "--method", "fit"], "--method fit"),
    (_phi(mu="3", method="fit"), "k = 3.5 mu (1 + e_w) must lie in [0, 10]"),
    (_phi(method="series"), "--method series"),  # k = 1.995 >= 1
    ([*_phi(), "--bogus"], "unrecognized arguments: --bogus"),
    (["phi", "--slip", "0.5"], "required"),
    # refit
    (["refit", "--law", "steel"], "--law: invalid choice"),
    (["refit", "--mu", "-0.3", "--e-w", "0.9"], "--mu"),
    (["refit", "--mu", "0.3"], "--e-w"),
    (["refit", "--e-w", "0.9"], "--mu"),
    (["refit", "--mu", "0.3", "--e-w", "1.5"], "--e-w"),
    (["refit", "--mu", "nan", "--e-w", "0.5"], "--mu"),
    (["refit", "--mu", "1e308", "--e-w", "0.5"], "overflow"),
    (["refit", "--c", "/nonexistent/dir/x.c"], "/nonexistent/dir"),
    (["refit", "--fortran", "/nonexistent/dir/x.f90"], "--fortran"),
    (["refit", "--json-file", "."], "directory"),
    (["refit", "--json-file", "/proc/nope.json"], "cannot be written"),  # root passes access()
    (["refit", "--c", "/proc/x.c"], "cannot be written"),
    (["refit", "--c", "{tmp}/a", "--fortran", "{tmp}/a"], "same file"),
    # table
    (["table", "--bogus"], "python -m jaxbc table: error: unrecognized arguments"),
    # bench
    (["bench", "--points", "0"], "--points"),
    (["bench", "--points", "-5"], "--points"),
    (["bench", "--points", "1.5"], "whole number"),
    (["bench", "--points", "inf"], "--points"),
    (["bench", "--points", "1e300"], "--points"),
    (["bench", "--repeats", "x"], "--repeats"),
    (["bench", "--json", "out.json"], "unrecognized arguments"),
    (["bench", "--json-file", "/nonexistent/dir/b.json"], "/nonexistent/dir"),
    (["bench", "--png", "/proc/x.png"], "cannot be written"),
    (["bench", "--json-file", "{tmp}/b", "--png", "{tmp}/b"], "same file"),
    # scene
    (["scene", "--mu", "-0.3", "--e-w", "0.9"], "--mu"),
    (["scene", "--mu", "0.3", "--e-w", "1.5"], "--e-w"),
    (["scene", *WALL, "--rtol", "0"], "--rtol"),
    (["scene", *WALL, "--rtol", "2"], "--rtol: must lie in (0, 1)"),
    (["scene", *WALL, "--rtol", "-1e-3"], "--rtol: must lie in (0, 1)"),
    (["scene", *WALL, "--rtol", "nan"], "--rtol"),
    (["scene", "--mu", "1e308", "--e-w", "0.9"], "overflow"),
    (["scene", *WALL, "--law", "soft"], "--law: invalid choice"),
    (["scene", *WALL, "--kinematics", "3d"], "--kinematics: invalid choice"),
    (["scene", "--e-w", "0.9"], "--mu"),
    # export
    (["export", *WALL], "--fortran FILE, --c FILE and/or --openfoam DIR"),
    (["export", *WALL, "--c", "/nonexistent/dir/w.c"], "does not exist"),
    (["export", *WALL, "--c", "/proc/x.c"], "cannot be written"),
    (["export", *WALL, "--fortran", "{tmp}/x", "--c", "{tmp}/x"], "same file"),
    (["export", *WALL, "--fortran", "{tmp}/x", "--c", "{tmp}/./x"], "same file"),
    (["export", *WALL, "--c", "{tmp}/x", "--rtol", "-1e-3"], "--rtol"),
    (["export", "--mu", "inf", "--e-w", "0.9", "--c", "{tmp}/x"], "--mu"),
    # figures
    (["figures"], "--png"),
    (["figures", "--png", "/dev/null/figs"], "--png"),
    (["figures", "--png", "/proc/figs"], "cannot be written"),
    (["figures", "--png", "{tmp}", "--only", "fig99"], "fig99"),
    # the program itself
    (["nonsense"], "invalid choice"),
    ([], "give a command"),
    (["--bogus"], "unrecognized arguments"),
]


@pytest.mark.parametrize("argv,match", BAD, ids=[" ".join(a) or "(none)" for a, _ in BAD])
def test_bad_arguments_exit_2_with_one_line_before_any_work(argv, match, tmp_path, capsys,
                                                           monkeypatch):  # fmt: skip
    from jaxbc.apps import cli

    def no_work(args):
        raise AssertionError("the work started before the arguments were checked")

    for name, (check, _) in cli.COMMANDS.items():
        monkeypatch.setitem(cli.COMMANDS, name, (check, no_work))
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    before = sorted(tmp_path.iterdir())
    assert main(argv) == 2
    cap = capsys.readouterr()
    err = cap.err.strip()
    assert len(err.splitlines()) == 1 and match in err, err
    # named after the subcommand that refuses it, not the program
    sub = argv[0] if argv and argv[0] in cli.COMMANDS else None
    assert err.startswith(f"python -m jaxbc {sub}: error:" if sub else "python -m jaxbc: error:")
    assert "expected one argument" not in err
    assert not cap.out
    assert sorted(tmp_path.iterdir()) == before  # the checks leave no file behind


def test_bad_arguments_end_to_end_one_line():
    # as a user runs it: the same line from a new process, no traceback
    err = one_error_line(run_cli(*_phi(slip="-5e1", theta="-1e-3")))
    assert err == "python -m jaxbc phi: error: argument --theta: must lie in [0, inf); got -1e-3"


def test_negative_numbers_are_values_then_judged_by_range(capsys):
    # issue 15 defect 14: `--dudn -5e1` was "expected one argument"; Eq. 46 with dudn < 0
    assert main([*_phi(), "--d-p", "1e-3", "--dudn", "-5e1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    u = 0.5 + 1e-3 * 50 / 4
    assert out["u_contact"] == pytest.approx(u, rel=1e-15)
    assert out["r"] == pytest.approx(u / math.sqrt(0.03), rel=1e-15)
    assert main(["scene", *WALL, "--rtol", "-1e-3"]) == 2
    assert "must lie in (0, 1); got -1e-3" in capsys.readouterr().err


def _strict_json(text):
    def not_json(name):  # Infinity/NaN are not JSON: strict parsers (jq) reject them
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=not_json)


def test_phi_json_k_is_never_infinity(capsys):
    # issue 15 defect 14: `--mu 1e308` printed "k": Infinity; now refused, and a huge finite k
    # prints strict JSON with phi' within its bounds [0, 1/7] (docs/model.md)
    assert main(_phi(mu="1e308") + ["--json"]) == 2
    assert "overflow" in capsys.readouterr().err
    assert main(_phi(mu="1e300") + ["--json"]) == 0
    out = _strict_json(capsys.readouterr().out)
    assert out["k"] == pytest.approx(3.5 * 1e300 * 1.9, rel=1e-15)
    assert 0 <= out["phi_prime"] <= 1 / 7


def _mp_phi(r, k):
    from tests.reference.rigid_planar import phi_prime as mp_rigid

    return float(mp_rigid(abs(r), k, dps=20)[0])


def test_phi_spin_reversal_prints_phi_u_slip(capsys):
    # issue 15 defect 15: phi = -0.1508 with status 0 and no word. u = u_sl - d_p/4 dudn
    # = 0.005 - 0.0125 < 0: the contact slips backwards and phi u_sl = phi'(u/sqrt(3 Theta)) u
    # (Eq. 45-46) points against u_sl: the spin reverses the momentum transfer.
    args = _phi(slip="0.005", theta="0.01") + SPIN
    assert main([*args, "--json"]) == 0
    out = _strict_json(capsys.readouterr().out)
    u, k = 0.005 - 1e-3 * 50 / 4, 3.5 * 0.3 * 1.9
    ref = _mp_phi(u / math.sqrt(0.03), k)
    assert out["phi_u_slip"] == pytest.approx(ref * u, rel=1e-13)
    assert out["phi"] == pytest.approx(ref * u / 0.005, rel=1e-13) and out["phi"] < 0
    assert out["spin_reverses"] is True
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "spin reverses the momentum transfer" in text and "phi u_sl = -0.000754" in text


def test_phi_zero_slip_with_spin_prints_the_finite_product(capsys):
    # issue 15 defect 15: `--slip 0` printed phi = -inf; phi is undefined there, phi u_sl not
    args = _phi(slip="0", theta="0.01") + SPIN
    assert main([*args, "--json"]) == 0
    out = _strict_json(capsys.readouterr().out)
    u = -1e-3 * 50 / 4
    assert out["phi"] is None
    assert out["phi_u_slip"] == pytest.approx(_mp_phi(u / math.sqrt(0.03), 1.995) * u, rel=1e-13)
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "phi  = undefined" in text and "inf" not in text and "nan" not in text


VALID_EXTREMES = [
    _phi(slip="0", theta="0"),  # r = 0/0: the limit r = 0
    _phi(theta="0"),  # r = inf: phi' = 0
    _phi(slip="-1e300", theta="1e-300"),  # r overflows to -inf: the same limit
    _phi(slip="1e-300", theta="1e300"),
    _phi(mu="0"),  # frictionless: phi' = 0
    _phi(mu="1e300"),
    _phi(mu="5e-324", e_w="0"),  # the smallest subnormal friction
    _phi(e_w="1"),
    [*_phi(), "--d-p", "5e-324", "--dudn", "1e300"],
    [*_phi(), "--d-p", "1e-3", "--dudn", "-1e300"],
    [*_phi(law="wu", kinematics="full"), "--d-p", "1e-3", "--dudn", "2000"],
    _phi(law="wu", method="surrogate", mu="0"),
]


@pytest.mark.parametrize("argv", VALID_EXTREMES, ids=" ".join)
def test_valid_extreme_values_print_numbers_within_bounds(argv, capsys):
    assert main([*argv, "--json"]) == 0
    out = _strict_json(capsys.readouterr().out)
    assert 0 <= out["phi_prime"] <= 1 / 7  # docs/model.md: phi' in [0, 1/7]
    # phi u_sl = phi' u: as large as u / 7 and of its sign
    u = out["u_contact"]
    assert abs(out["phi_u_slip"]) <= abs(u) / 7 and out["phi_u_slip"] * u >= 0
    assert out["phi"] is None or math.isfinite(out["phi"])


def test_phi_kinematics_checks_the_readme_export_value(capsys):
    # issue 17: `phi` had no --kinematics, so `export --law wu --kinematics full` could not be
    # checked: phi --kinematics full and its wall model (--rtol) agree with the shipped mpmath
    # table (scripts/make_law_reference.py) at k = 2.5, and differ from the planar value
    row = next(
        x
        for x in LAW_REF["values"]
        if (x["law"], x["kinematics"], x["k"]) == ("wu", "full", "2.5") and float(x["r"]) > 0
    )
    r, ref = float(row["r"]), float(row["phi"])
    mu = repr(2.5 / 7)  # e_w = 1: k = 3.5 mu 2 = 2.5
    args = _phi(slip=repr(r * math.sqrt(3 * 0.01)), mu=mu, e_w="1", law="wu")
    assert main([*args, "--kinematics", "full", "--rtol", "1e-10", "--json"]) == 0
    out = _strict_json(capsys.readouterr().out)
    assert out["kinematics"] == "full"
    assert out["phi_prime"] == pytest.approx(ref, rel=1e-9)
    model = out["wall_model"]
    assert model["phi_prime"] == pytest.approx(ref, rel=1e-10)
    assert 0 < model["certified_max_rel_error"] <= 1e-10
    assert main([*args, "--json"]) == 0
    planar = _strict_json(capsys.readouterr().out)["phi_prime"]
    assert abs(planar / ref - 1) > 1e-3


def test_library_exception_is_not_a_usage_error(monkeypatch):
    # issue 16: a library exception (a bug) shows as what it is, not "usage error, status 2"
    import jaxbc

    def broken(*args, **kwargs):
        raise ValueError("a bug in the library")

    monkeypatch.setattr(jaxbc, "effective_specularity", broken)
    with pytest.raises(ValueError, match="a bug in the library"):
        main(_phi())


def test_parsing_and_checks_import_no_jax():
    # issue 17: every call imported JAX before parsing (4 s for a usage error). The CLI runs
    # with jax, jaxlib and numpy unimportable: --help and bad arguments still work
    code = (
        "import sys\n"
        "sys.modules['jax'] = sys.modules['jaxlib'] = sys.modules['numpy'] = None\n"
        f"sys.path.insert(0, {str(ROOT)!r})\n"
        "from jaxbc.apps import cli\n"
        "codes = [cli.main([*a.split()]) for a in sys.argv[1:]]\n"
        "top = ('jax', 'jaxlib', 'numpy', 'scipy')\n"
        "loaded = [m for m, v in sys.modules.items() if v and m.split('.')[0] in top]\n"
        "print('RESULT', codes, sorted(loaded))\n"
    )
    calls = [f"{c} --help" for c in SUBCOMMANDS] + [
        "phi --slip 0.5 --theta -1 --mu 0.3 --e-w 0.9",
        # issue 24: these asked the library (JAX, 1.5-2.4 s) about the method before refusing
        "phi --slip 0.5 --theta 0.01 --mu 0.3 --e-w 0.9 --d-p 1e-3",
        "phi --slip 0.5 --theta 0.01 --mu 0.3 --e-w 0.9 --method series",
        "phi --slip 0.5 --theta 0.01 --mu 0.3 --e-w 0.9 --method exact --law wu",
        "phi --slip 0.5 --theta 0.01 --mu 0.3 --e-w 0.9 --kinematics full --method fit",
        "phi --slip 0.5 --theta 1e308 --mu 0.3 --e-w 0.9",
        "phi --slip 0.5 --theta 0.01 --mu 1e308 --e-w 0.9",
        "phi --slip 0.5 --theta 0.01 --mu 1e300 --e-w 0.9 --rtol 1e-10",
        "export --mu 1e300 --e-w 0.9 --c /tmp/never-written.c",
        "refit --c /proc/x.c",
        "bench --points 0",
        "scene --mu 0.3 --e-w 0.9 --rtol 2",
        "export --mu 0.3 --e-w 0.9 --c /proc/x.c",
        "figures --png /proc/x",
    ]
    res = subprocess.run(
        [sys.executable, "-c", code, *calls], capture_output=True, text=True, check=True
    )
    expected = [0] * len(SUBCOMMANDS) + [2] * (len(calls) - len(SUBCOMMANDS))
    assert res.stdout.splitlines()[-1] == f"RESULT {expected} []", (res.stdout, res.stderr)


def test_cli_names_match_the_library():
    # the parser writes them out so that it needs no JAX; they must stay the library's
    from jaxbc.apps import arguments
    from jaxbc.apps.figures import FIGURES
    from jaxbc.methods import METHOD_NAMES

    assert arguments.METHODS == METHOD_NAMES
    assert arguments.FIGURE_NAMES == tuple(FIGURES)


@pytest.mark.parametrize("sub", SUBCOMMANDS)
def test_help_is_plain_text(sub, capsys):
    # issue 17: `table --help` showed reST (``phi'``), `scene --help` "export a wall's model"
    assert main([sub, "--help"]) == 0
    out = capsys.readouterr().out
    assert "``" not in out and ":mod:" not in out and ":func:" not in out
    if sub == "scene":
        assert "export" not in out


def test_bench_points_as_the_help_writes_them():
    # issue 17: `--points 1e6` was refused although the help writes the default as 1e6
    from jaxbc.apps.cli import _parser

    args = _parser().parse_args(["bench", "--points", "1e6", "--repeats", "3"])
    assert (args.points, args.repeats) == (1_000_000, 3)
    sub = next(a for a in _parser()._actions if a.dest == "command").choices["bench"]
    assert "default 1e6" in " ".join(sub.format_help().split())


def test_bench_text_output_has_no_json_block(monkeypatch, capsys):
    # issue 17: `bench --quick` printed a raw JSON block without --json
    from jaxbc.apps import bench

    summary = {"default_nodes": 24, "quadrature_max_rel_err": 3e-16, "ratio_vs_quadax": None}
    monkeypatch.setattr(bench, "run", lambda **kw: {"rows": [], "summary": summary, "notes": []})
    assert main(["bench", "--quick"]) == 0
    out = capsys.readouterr().out
    assert "{" not in out and "default nodes: 24" in out and "ratio vs quadax: -" in out
    assert main(["bench", "--quick", "--json"]) == 0
    assert _strict_json(capsys.readouterr().out)["summary"]["default_nodes"] == 24


def test_output_checks_leave_existing_files_unchanged(tmp_path, capsys):
    # the writability check opens the file: an existing one keeps its contents
    from jaxbc.apps.arguments import UsageError, check_outputs

    old = tmp_path / "old.c"
    old.write_text("keep")
    check_outputs([("--c", old), ("--fortran", tmp_path / "new.f90")])
    assert old.read_text() == "keep" and not (tmp_path / "new.f90").exists()
    with pytest.raises(UsageError, match="same file"):
        check_outputs([("--c", old), ("--fortran", tmp_path / ".." / tmp_path.name / "old.c")])


def test_phi_rtol_below_the_floor_is_one_line(capsys):
    # the wall model the library declines for this rtol: a usage error, as for export
    assert main([*_phi(), "--rtol", "1e-17"]) == 2
    cap = capsys.readouterr()
    err = cap.err.strip()
    assert len(err.splitlines()) == 1 and not cap.out
    assert err.startswith("python -m jaxbc phi: error: --rtol 1e-17") and "floor" in err


# ---- issue 24: the command line as a user types it


def _checks_only(monkeypatch):
    """`main` with every command's work replaced by an error: only the checks run."""
    from jaxbc.apps import cli

    def no_work(args):
        raise AssertionError("the checks passed")

    for name, (check, _) in cli.COMMANDS.items():
        monkeypatch.setitem(cli.COMMANDS, name, (check, no_work))


def test_cli_method_rules_match_the_library():
    # phi's checks judge --method by METHOD_RULES, written out so that they need no JAX: the
    # rules must be the library's (what it supports, its range of k and whether it is open)
    from jaxbc.apps.arguments import KINEMATICS, LAWS, METHOD_RULES, METHODS
    from jaxbc.apps.cli import _method_used
    from jaxbc.methods import as_method, auto_method

    assert set(METHOD_RULES) == set(METHODS) - {"auto"}
    for law in LAWS:
        for kin in KINEMATICS:
            assert _method_used("auto", law, kin) == auto_method(law, kin).name
            for name, rule in METHOD_RULES.items():
                supported = law in rule["laws"] and kin in rule["kinematics"]
                if not supported:
                    with pytest.raises(ValueError, match="does not support"):
                        as_method(name, law, kin)
                    continue
                m = as_method(name, law, kin)
                assert m.k_range(law) == (0.0, rule["k_max"].get(law, math.inf)), (name, law)
                assert m.k_hi_open == rule["k_max_open"], name


@pytest.mark.parametrize("law", ["rigid", "wu"])
def test_cli_phi_method_checks_refuse_what_the_library_refuses(law, monkeypatch, capsys):
    # every method, kinematics and k on both sides of each range end (k = 7 mu with e_w = 1):
    # the CLI refuses (status 2, before any JAX) exactly the calls for which
    # jaxbc.effective_specularity raises ValueError
    import jaxbc

    _checks_only(monkeypatch)
    for k in (0.0, 0.5, 1.0 - 1e-12, 1.0, 9.99, 10.0, 10.000000001, 11.0, 1e4):
        mu = k / 7.0
        k_cli = 3.5 * mu * 2.0  # the k the CLI computes (Eq. 39)
        for kin in ("planar", "full"):
            for method in ("auto", "exact", "series", "fit", "quadrature", "surrogate"):
                argv = _phi(mu=repr(mu), e_w="1", law=law, kinematics=kin, method=method)
                try:
                    jaxbc.effective_specularity(0.5, k_cli, law=law, kinematics=kin, method=method)
                    refused = False
                except ValueError:
                    refused = True
                try:
                    status = main(argv)
                except AssertionError:  # the checks passed: the work would start
                    status = 0
                err = capsys.readouterr().err
                assert (status == 2) == refused, (argv, err)
                if refused:
                    assert err.startswith(f"python -m jaxbc phi: error: --method {method}:"), err


def test_cli_numbers_in_messages_are_rounded(monkeypatch, capsys, tmp_path):
    # `k = 1.995`, not the `1.9949999999999999` that 3.5 * 0.3 * 1.9 is in binary
    from jaxbc.apps.arguments import number

    assert 3.5 * 0.3 * 1.9 != 1.995 and number(3.5 * 0.3 * 1.9) == "1.995"
    assert number(0.3) == "0.3" and number(1e-17) == "1e-17" and number(6.65e300) == "6.65e+300"
    # never rounded onto a range's end it is not
    assert number(10.000000001, avoid=(10.0,)) == "10.000000001"
    assert number(10 + 2**-49, avoid=(10.0,)) not in ("10", "10.0")
    _checks_only(monkeypatch)
    assert main(_phi(method="series")) == 2
    err = capsys.readouterr().err
    assert "got 1.995 " in err and "99999" not in err, err
    # the exported sources' headers
    monkeypatch.undo()
    c, f = tmp_path / "w.c", tmp_path / "w.f90"
    assert main(["export", *WALL, "--c", str(c), "--fortran", str(f), "--quiet"]) == 0
    for src in (c.read_text(), f.read_text()):
        header = src.split("jaxbc_wall_coef")[0].split("double precision")[0]
        assert "k = 1.995" in header and "99999" not in header, header


def test_cli_export_huge_friction_blames_mu_not_rtol(tmp_path):
    # `export --mu 1e300` blamed --rtol (never passed) and printed the law's Python repr
    out = tmp_path / "w.c"
    err = one_error_line(run_cli("export", "--mu", "1e300", "--e-w", "0.9", "--c", out))
    assert err.startswith("python -m jaxbc export: error: --mu 1e+300 and --e-w 0.9 give k")
    assert "6.65e+300" in err and "[0, 10000]" in err
    assert "--rtol" not in err and "RigidBody(" not in err and "Array(" not in err
    assert not out.exists()
    # phi asks for a wall model with --rtol: the same wall, the same words
    err = one_error_line(run_cli(*_phi(mu="1e300"), "--rtol", "1e-10"))
    assert "--mu 1e+300 and --e-w 0.9 give k" in err and "Array(" not in err


def test_cli_wall_model_k_max_is_the_library_s():
    from jaxbc._src.methods.wall_model import K_MAX
    from jaxbc.apps.arguments import WALL_MODEL_K_MAX

    assert WALL_MODEL_K_MAX == K_MAX


def test_cli_one_option_scheme_for_every_command():
    # refit --write-c against export --c; --quiet in two commands only: one scheme now. Every
    # command takes --json and --quiet; an option that writes names its format
    import argparse

    from jaxbc.apps.cli import _parser

    subs = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    outputs = {"--c", "--fortran", "--json-file", "--png", "--openfoam"}
    for name, sub in subs.choices.items():
        opts = {o for a in sub._actions for o in a.option_strings}
        assert {"--json", "--quiet", "--help"} <= opts, name
        assert not any(o.startswith(("--write", "--out")) for o in opts), (name, opts)
        for action in sub._actions:
            if action.metavar in ("FILE", "DIR"):
                assert action.option_strings[-1] in outputs, (name, action.option_strings)


def test_cli_version(tmp_path):
    import tomllib

    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    res = run_cli("--version", blocked=["jax"])  # no JAX needed to say it
    assert res.returncode == 0 and res.stdout == f"python -m jaxbc {version}\n", res


def test_cli_table_module_bad_argument_is_one_line():
    # `python -m jaxbc.table --bogus` printed the whole usage block
    res = run_table_module("--bogus")
    err = one_error_line(res)
    assert err == (
        "python -m jaxbc.table: error: unrecognized arguments: --bogus "
        "(see python -m jaxbc.table --help)"
    )
    assert not res.stdout


def test_cli_phi_auto_says_which_method_it_used(capsys):
    # docs/methods.md: auto is exact for the rigid body with the planar step, quadrature else
    for law, kin, used in [("rigid", "planar", "exact"), ("wu", "planar", "quadrature"),
                           ("rigid", "full", "quadrature")]:  # fmt: skip
        argv = _phi(law=law, kinematics=kin)
        assert main([*argv, "--json"]) == 0
        out = _strict_json(capsys.readouterr().out)
        assert (out["method"], out["method_used"]) == ("auto", used)
        assert main(argv) == 0
        assert f"method = auto ({used})" in capsys.readouterr().out
    assert main([*_phi(method="quadrature"), "--json"]) == 0
    assert _strict_json(capsys.readouterr().out)["method_used"] == "quadrature"


class _Terminal(io.StringIO):
    """A stderr that says it is a terminal: tqdm draws its bar there."""

    def isatty(self):
        return True


def test_cli_progress_bar_on_a_terminal_only_and_never_on_stdout(tmp_path, monkeypatch, capsys):
    # figures (over a few seconds) shows a bar on stderr when it is a terminal; never with
    # --quiet, never on stdout (the --json output parses), none when stderr is not a terminal
    argv = ["figures", "--png", str(tmp_path), "--only", "fig2", "fig3", "--json"]
    for quiet in (False, True):
        term = _Terminal()
        monkeypatch.setattr(sys, "stderr", term)
        assert main([*argv, "--quiet"] if quiet else argv) == 0
        out = json.loads(capsys.readouterr().out)
        assert [Path(p).name for p in out["figures"]] == ["fig2.png", "fig3.png"]
        shown = term.getvalue()
        if quiet:
            assert shown == ""
        else:
            assert "drawing fig3" in shown and "2/2" in shown and "figure" in shown, shown
    monkeypatch.undo()
    assert main(argv) == 0
    cap = capsys.readouterr()
    assert cap.err == "" and json.loads(cap.out)


def test_only_the_entry_points_import_the_cli():
    # issue 27: bench, scene and table imported `cli` for its helpers (a cycle): they share
    # `jaxbc.apps.arguments`, and only `python -m jaxbc` and `python -m jaxbc.table` start it
    import ast

    importers = set()
    for path in sorted((ROOT / "jaxbc").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                mod = ("." * node.level) + (node.module or "")
                names = {a.name for a in node.names}
                if mod.endswith("apps.cli") or (mod.endswith("apps") and "cli" in names):
                    importers.add(path.relative_to(ROOT).as_posix())
            elif isinstance(node, ast.Import):
                if any(a.name == "jaxbc.apps.cli" for a in node.names):
                    importers.add(path.relative_to(ROOT).as_posix())
    assert importers == {"jaxbc/__main__.py", "jaxbc/table.py"}, importers
