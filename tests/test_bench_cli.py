"""``python -m jaxbc bench --quick [--json]`` end to end, from a checkout and from an install.

Row errors are measured by the benchmark against the closed form (rigid, planar) and the mpmath
table jaxbc/data/law_reference.json; these tests check that the command runs, what it prints and
that those errors are what the quadrature promises (1e-10 at its default 24 nodes).
"""

import json
import shutil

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
