"""``python -m jaxbc bench --quick [--json]`` end to end, from a checkout and from an install.

Row errors are measured by the benchmark against the closed form (rigid, planar) and the mpmath
table jaxbc/data/law_reference.json; these tests check that the command runs, what it prints and
that those errors are what the quadrature promises (1e-10 at its default 24 nodes).
"""

import json
import shutil
import sys

from tests.test_cli import ROOT, run_cli


def _row_error(rows, name):
    return next(r["max_rel_err"] for r in rows if r["method"] == name)


def test_bench_quick_json_installed_without_peers(tmp_path):
    # what a wheel installs: the package alone (no benchmarks/, no tests/), and no scipy, quadax
    site = tmp_path / "site"
    shutil.copytree(ROOT / "jaxbc", site / "jaxbc", ignore=shutil.ignore_patterns("__pycache__"))
    res = run_cli(
        "bench",
        "--quick",
        "--json",
        blocked=["scipy", "quadax"],
        pythonpath=site,
        expect_root=site,
        cwd=tmp_path,
    )
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)  # all of stdout: one JSON object
    assert set(out) == {"rows", "summary", "notes"}
    names = [row["method"] for row in out["rows"]]
    assert "quadrature rigid planar n=24" in names
    assert not any("scipy" in n.lower() or "quadax" in n for n in names)
    # the mpmath table ships in jaxbc/data: the Wu and full-kinematics rows are there
    assert {"quadrature wu planar n=24", "quadrature wu full n=24"} <= set(names)
    notes = " ".join(out["notes"])
    assert "scipy not installed" in notes
    assert "method" in res.stderr  # the table went to stderr
    assert "note: quadax row left out with --quick" in res.stderr
    # the errors the quadrature promises at its default 24 nodes (vs the closed form and the
    # mpmath table), and Eq. 43's 7e-2
    rows = out["rows"]
    assert _row_error(rows, "quadrature rigid planar n=24") < 1e-10
    assert _row_error(rows, "quadrature wu planar n=24") < 1e-9
    assert 0.05 < _row_error(rows, "Eq. 43 fit (method='fit'), error over k <= 10") < 0.1
    assert out["summary"]["quick"] is True


def test_bench_notes_follow_the_table_and_a_bar_counts_the_rows(monkeypatch, capsys):
    # issue 24: a `note:` stood in the middle of the table, and 11 minutes ran with no progress
    from jaxbc.apps import bench
    from jaxbc.apps.cli import main
    from tests.test_cli import _Terminal

    def row(name):
        return {"method": name, "max_rel_err": 1e-12, "values_per_s": 1e6, "compile_s": 0.1}

    tasks = [(f"row {i}", lambda i=i: row(f"row {i}")) for i in range(3)]
    tasks.insert(0, ("quadrature rigid planar n=24", lambda: row("quadrature rigid planar n=24")))
    meta = {"points": 10, "repeats": 1, "quick": True}
    monkeypatch.setattr(bench, "plan", lambda *a: (tasks, ["left out: a peer"], meta))
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    assert main(["bench", "--quick"]) == 0
    lines = capsys.readouterr().out.splitlines()
    rows = [i for i, line in enumerate(lines) if line.startswith(("row ", "quadrature"))]
    notes = [i for i, line in enumerate(lines) if line.startswith("note:")]
    assert len(rows) == 4 and notes == [rows[-1] + 1], lines
    assert "4/4" in term.getvalue() and "row" in term.getvalue()  # the bar, on stderr
    # --json: the table and its notes on stderr, one JSON object on stdout; --quiet: nothing
    monkeypatch.setattr(sys, "stderr", _Terminal())
    assert main(["bench", "--quick", "--json", "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["notes"] == ["left out: a peer"]
    assert sys.stderr.getvalue() == ""


def test_bench_scipy_integration_warnings_are_counted_not_printed():
    # issue 24: SciPy's IntegrationWarnings leaked into the table; at 50 points quad misses
    # epsrel = 1e-13 at some: counted (a note), none escapes
    import warnings

    import jax.numpy as jnp
    import numpy as np

    from jaxbc.apps import bench

    R, K = bench.error_set()
    ref = np.asarray(bench.phi_prime_exact(jnp.asarray(R), jnp.asarray(K)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        row, warned = bench._scipy_quad_row_quietly(R, K, ref, 50)
    assert warned > 0 and row["max_rel_err"] < 1e-6


def test_bench_exact_row_is_measured_against_mpmath():
    # issue 24: exact's row showed 0.00e+00, its error against itself; against the shipped
    # 40-digit mpmath table it is a few ulps (4.4e-16, REFERENCE_ERRORS of the wall model)
    from jaxbc.apps import bench

    tasks, _, _ = bench.plan(quick=True, points=100, repeats=1)
    name, make = tasks[0]
    row = make()
    assert name == row["method"] and "vs mpmath" in name
    assert 0 < row["max_rel_err"] < 1e-15
