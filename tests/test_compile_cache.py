"""The run's persistent compilation cache (tests/conftest.py) and what relies on it.

Checked against JAX's own monitoring events, in fresh processes that share a fresh cache
directory: the second process loads the program the first compiled (a cache hit), and
`tests/compile_count.py` counts that load as a compilation in both, so a test asserting that
nothing compiles means no new program, cached or not. The benchmarks that time first calls
pass no cache to their children.
"""

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import jax
import pytest

import jaxbc
from tests.compile_count import without_compilation_cache

ROOT = Path(__file__).resolve().parents[1]

CHILD = """
import json, jax, numpy as np
from tests.compile_count import count_compilations
hits = []
jax.monitoring.register_event_listener(
    lambda e, **_: hits.append(e) if e == "/jax/compilation_cache/cache_hits" else None)
with count_compilations() as c:
    y = jax.jit(lambda x: jax.numpy.sin(x) * 3.0 + x)(np.arange(5.0))
print(json.dumps(dict(count=c.count, hits=len(hits), y=float(y.sum()))))
"""


def _child(cache):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "JAX_PLATFORMS": "cpu"}
    env.update(JAX_COMPILATION_CACHE_DIR=str(cache), JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS="0")
    res = subprocess.run(
        [sys.executable, "-c", CHILD], capture_output=True, text=True, env=env, cwd=ROOT
    )
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout.strip().splitlines()[-1])


def test_a_cached_program_counts_as_a_compilation(tmp_path):
    first, second = _child(tmp_path / "cache"), _child(tmp_path / "cache")
    assert (first["count"], first["hits"]) == (1, 0)  # compiled and written
    assert (second["count"], second["hits"]) == (1, 1)  # loaded, and counted
    assert first["y"] == second["y"]


def test_this_run_gives_its_subprocesses_one_fresh_cache():
    assert jax.config.jax_compilation_cache_dir is None  # a test process compiles in memory
    if os.environ.get("JAXBC_TEST_XLA_CACHE", "1") == "0":
        assert "JAX_COMPILATION_CACHE_DIR" not in os.environ
        return
    directory = os.environ["JAX_COMPILATION_CACHE_DIR"]
    assert os.environ["JAXBC_TEST_XLA_CACHE_RUN"] == directory and os.path.isdir(directory)


def _module(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_first_call_benchmarks_read_no_cache(monkeypatch):
    monkeypatch.setenv("JAX_COMPILATION_CACHE_DIR", "/nonexistent/cache")
    assert "JAX_COMPILATION_CACHE_DIR" not in without_compilation_cache()
    for name in ("first_call", "batch"):
        env = _module(name).child_env()
        assert "JAX_COMPILATION_CACHE_DIR" not in env, name
        assert env == without_compilation_cache(), name  # the rest as it is


ENABLED = """
import json, sys, jax, numpy as np
import jaxbc
hits = []
jax.monitoring.register_event_listener(
    lambda e, **_: hits.append(e) if e == "/jax/compilation_cache/cache_hits" else None)
jax.block_until_ready(jax.jit(lambda x: x + 1.0)(np.arange(3.0)))  # compiled before the call
jaxbc.enable_compilation_cache(sys.argv[1])
y = jaxbc.wall_model(jaxbc.RigidBody(0.3, 0.9), rtol=1e-5)(np.linspace(0.0, 3.0, 7))
print(json.dumps(dict(hits=len(hits), y=[float(v) for v in y],
                      dir=jax.config.jax_compilation_cache_dir)))
"""


def test_enable_compilation_cache_serves_a_second_process(tmp_path):
    """`jaxbc.enable_compilation_cache(path)`, called after an earlier compilation: the first
    process writes the wall model's programs (each compiles in well under JAX's default 1 s
    threshold), the second loads them (JAX's own cache-hit events) and gets the same values."""
    cache = tmp_path / "new" / "cache"
    env = {**without_compilation_cache(), "PYTHONPATH": str(ROOT), "JAX_PLATFORMS": "cpu"}

    def child():
        res = subprocess.run(
            [sys.executable, "-c", ENABLED, str(cache)], capture_output=True, text=True,
            env=env, cwd=ROOT,
        )  # fmt: skip
        assert res.returncode == 0, res.stderr
        return json.loads(res.stdout.strip().splitlines()[-1])

    first, second = child(), child()
    assert first["hits"] == 0 and first["dir"] == str(cache)
    assert any(cache.iterdir())  # programs written
    assert second["hits"] >= 2  # the build and the evaluator, at least
    assert first["y"] == second["y"]


def test_enable_compilation_cache_empty_path():
    with pytest.raises(ValueError, match="path"):
        jaxbc.enable_compilation_cache("")
