"""``benchmarks/batch.py`` end to end with tiny sizes: it runs and reports what it promises.

No timing is asserted (speed lives in the benchmark's output): the JSON fields are there and
consistent (the ratios are the quotients of the times reported, the parts of the first call
add up to it), every entry of the batch converged, and the batch's middle entry equals the same
wall solved alone at the top level (another program, compiled with other options).
"""

import json
import os
import subprocess
import sys

from tests.test_cli import ROOT


def test_batch_benchmark_quick_json():
    env = {**os.environ, "PYTHONPATH": str(ROOT), "JAX_PLATFORMS": "cpu"}
    cmd = [sys.executable, str(ROOT / "benchmarks" / "batch.py"), "--quick", "--batch", "4",
           "--cells", "16", "--scenes", "couette", "--options", "fast", "--json", "-"]  # fmt: skip
    res = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)  # all of stdout: one JSON object
    assert (doc["batch"], doc["cells"], doc["quick"], doc["options"]) == (4, 16, True, "fast")
    assert doc["targets"] == {"per_solve": 0.15, "compile": 1.5}
    assert set(doc["scenes"]) == {"couette"}
    r = doc["scenes"]["couette"]
    single, batch, ratios = r["single"], r["batch"], r["ratios"]
    assert single["converged"] and batch["all_converged"] and batch["failed_mu"] == []
    assert 0 < batch["iterations"]["min"] <= batch["iterations"]["median"]
    assert batch["iterations"]["median"] <= batch["iterations"]["max"]
    parts = sum(batch[k] for k in ("trace", "lower", "compile", "first_run"))
    assert abs(parts - batch["compile_and_first_run"]) <= 1e-6 * parts
    later = batch["later_run"]
    assert abs(batch["later_per_solve"] * 4 - later) <= 1e-9 * later
    assert ratios["per_solve"] == batch["later_per_solve"] / single["later_solve"]
    assert ratios["compile"] == batch["compile_and_first_run"] / single["first_call"]
    assert batch["stablehlo_lines"] > 100
    assert r["rel_diff_vs_single"] < 1e-9
    assert "ratio per_solve" in res.stderr  # the table went to stderr
