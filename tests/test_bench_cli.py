"""``python -m jaxbc bench --quick [--json]`` end to end, from a checkout and from an install.

Row errors are measured by the benchmark against the closed form (rigid, planar) and the mpmath
table jaxbc/data/law_reference.json; these tests check that the command runs, what it prints and
that those errors are what the quadrature promises (1e-10 at its default 24 nodes).
"""

import json
import re
import resource
import shutil
import time

from tests.test_cli import ROOT, run_cli

#: CPU seconds (user + sys) of the whole ``--quick`` process: a measure of its work that does not
#: depend on how loaded the machine is (its wall time on a quiet 2-core CPU is about the same)
QUICK_LIMIT_CPU_S = 40


def _child_cpu_s():
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _row_error(text, name):
    m = re.search(rf"^{re.escape(name)}\s+(\S+)\s", text, flags=re.MULTILINE)
    assert m, (name, text)
    return float(m.group(1))


def test_bench_quick_from_checkout():
    t0, c0 = time.perf_counter(), _child_cpu_s()
    res = run_cli("bench", "--quick")
    wall, cpu = time.perf_counter() - t0, _child_cpu_s() - c0
    assert res.returncode == 0, res.stderr
    assert cpu < QUICK_LIMIT_CPU_S, (cpu, wall)
    out = res.stdout
    assert out.startswith("method") and "note: quadax row left out with --quick" in out
    assert _row_error(out, "quadrature rigid planar n=24") < 1e-10
    assert _row_error(out, "quadrature wu planar n=24") < 1e-9  # vs the mpmath table
    assert 0.05 < _row_error(out, "Eq. 43 fit (method='fit'), error over k <= 10") < 0.1
    assert json.loads(out[out.index("\n{") :])["quick"] is True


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
