"""python -m jaxbc."""

import json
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


@pytest.mark.parametrize(
    "argv",
    [
        ["phi", "--slip", "0.5", "--theta", "0.1", "--mu", "0.3", "--e-w", "1.5"],
        ["phi", "--slip", "0.5"],
        ["phi", "--slip", "x", "--theta", "0.1", "--mu", "0.3", "--e-w", "0.5"],
        ["phi", "--slip", "0.5", "--theta", "0.1", "--mu", "0.3", "--e-w", "0.5", "--d-p", "1"],
        ["phi", "--slip", "0.5", "--theta", "0.1", "--mu", "0.3", "--e-w", "0.5", "--method", "no"],
        ["nonsense"],
        [],
    ],
)
def test_bad_arguments_one_line_status_2(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err and len(err.splitlines()) == 1


def test_refit_eq44_only_writes_files(tmp_path, capsys):
    args = [
        "refit",
        "--no-surrogate",
        "--quiet",
        "--write-json",
        str(tmp_path / "c.json"),
        "--write-c",
        str(tmp_path / "c.c"),
        "--mu",
        "0.3",
        "--e-w",
        "0.9",
    ]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "paper" in out and "refit" in out and "PHIP0 =" in out
    data = json.loads((tmp_path / "c.json").read_text())
    assert len(data["eq44"]["refit"]) == 7
    assert "jaxbc_phip0" in (tmp_path / "c.c").read_text()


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
    double r[] = {0.0, 0.05, 0.3, 1.0, 3.0, 30.0, 1e9};
    double k[] = {0.01, 0.3, 0.95, 2.0, 10.0};
    for (int i = 0; i < 7; ++i)
        for (int j = 0; j < 5; ++j) printf("%%.17g\n", jaxbc_phip(r[i], k[j]));
    for (int j = 0; j < 5; ++j) printf("%%.17g\n", jaxbc_phip0(k[j]));
    return 0;
}
"""


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_c_snippets_compile_and_reproduce(tmp_path):
    p = load_surrogate("rigid")["params"]
    src = C_MAIN % (surrogate_c(p, max_rel_error=5.3e-4) + eq44_c())
    (tmp_path / "s.c").write_text(src)
    subprocess.run(
        ["gcc", "-std=c99", "-Wall", "-Werror", "-O2", "s.c", "-o", "s", "-lm"],
        cwd=tmp_path,
        check=True,
    )
    vals = np.array(
        [
            float(v)
            for v in subprocess.run(
                [str(tmp_path / "s")], capture_output=True, text=True, check=True
            ).stdout.split()
        ]
    )
    r = np.array([0.0, 0.05, 0.3, 1.0, 3.0, 30.0, 1e9])
    k = np.array([0.01, 0.3, 0.95, 2.0, 10.0])
    R, K = np.meshgrid(r, k, indexing="ij")
    jax_vals = np.asarray(effective_specularity(R, K, method="surrogate")).ravel()
    np.testing.assert_allclose(vals[:35], jax_vals, rtol=1e-13)
    from jaxbc.correlations import phi0_eq44

    np.testing.assert_allclose(vals[35:], np.asarray(phi0_eq44(k)), rtol=1e-13)


def test_fortran_snippets_are_well_formed():
    # gfortran is not installed here: check the structure and the line length (free form).
    for src in (surrogate_fortran(load_surrogate("rigid")["params"]), eq44_fortran()):
        lines = src.splitlines()
        assert all(len(line) <= 132 for line in lines)
        assert lines[-1].startswith("end function")
        assert src.count("(") == src.count(")")
        for i, line in enumerate(lines[:-1]):
            if line.rstrip().endswith("&"):
                assert lines[i + 1].strip()


def test_mfix_phip0():
    line = mfix_phip0(0.3, 0.9)
    val = float(line.split("=")[1].split("!")[0])
    assert val == pytest.approx(2 * np.arctan(1.995) / (7 * np.pi), rel=1e-9)
    with pytest.raises(ValueError, match="e_w"):
        mfix_phip0(0.3, 2.0)


def test_figures_written_as_png(tmp_path, capsys):
    out = tmp_path / "figs"
    assert main(["figures", "--out", str(out), "--only", "fig2", "fig3", "fig7", "--json"]) == 0
    files = json.loads(capsys.readouterr().out)["figures"]
    assert [Path(f).name for f in files] == ["fig2.png", "fig3.png", "fig7.png"]
    for f in files:
        assert Path(f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_figures_unknown_name_status_2(tmp_path, capsys):
    assert main(["figures", "--out", str(tmp_path), "--only", "fig99"]) == 2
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


def test_refit_eq44_for_wu(capsys):
    assert main(["refit", "--law", "wu", "--no-surrogate", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    paper, refit = out["eq44_errors"]["paper"], out["eq44_errors"]["refit"]
    # the paper's coefficients miss Wu's phi'_0 by 17%; the refit by under 1%
    assert paper["phi0_max_rel"] > 0.15 and refit["phi0_max_rel"] < 0.01
