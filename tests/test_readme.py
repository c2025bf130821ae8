"""The README's example runs and gives the values it states."""

import math
import pathlib
import re

import pytest

from tests.reference.rigid_planar import phi_prime as reference

README = (pathlib.Path(__file__).resolve().parents[1] / "README.md").read_text()


def test_readme_example_runs_and_matches_comments():
    code = re.search(r"```python\n(.*?)```", README, re.S).group(1)
    ns: dict = {}
    exec(compile(code, "README.md", "exec"), ns)  # noqa: S102
    ref = float(reference(0.5 / math.sqrt(0.03), 3.5 * 0.3 * 1.9, dps=30)[0])  # integral definition
    assert float(ns["phi"]) == pytest.approx(ref, rel=1e-13)
    assert ref == pytest.approx(0.044924509677, rel=1e-11)  # the value the README states
    assert float(ns["phi_spin"]) == pytest.approx(0.04483, rel=1e-4)
    assert float(ns["dphi_dmu"]) == pytest.approx(0.1406, rel=1e-3)
    assert float(ns["S"]) > 0 and float(ns["D"]) > 0


def test_ci_runs_the_readme_test_command():
    ci = (pathlib.Path(__file__).resolve().parents[1] / ".ci" / "run").read_text()
    command = [ln for ln in README.splitlines() if "pytest" in ln and ln.startswith("python3")][0]
    assert command.strip() in ci
