"""Test configuration: float64 by default (float32 tests pass float32 arrays explicitly), and
one persistent XLA compilation cache shared by every process of one test run.

The cache. A program is compiled once per process (JAX's in-memory cache), but one run has
many processes: the xdist workers, the notebook kernels, the CLI subprocesses of
`tests/test_cli.py`, the installed wheel's commands. The process that starts the run (the
xdist controller, or the only process without xdist) makes a fresh, empty directory and
exports it as `JAX_COMPILATION_CACHE_DIR` (with `JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS=0`:
every program is written), before any worker or subprocess starts; each process of the run,
this one included, reads and writes it, so a program compiled by one is loaded by the others.
The directory is removed when the run ends. A run never reads another run's cache.

What the cache does not change:

- `tests/compile_count.py` counts a program loaded from the cache as a compilation (JAX emits
  its compile event around the cache lookup; `tests/test_compile_cache.py` checks it), so a
  test that asserts that nothing compiles still fails if a new program is made;
- the benchmarks that time first calls (`benchmarks/first_call.py`, `benchmarks/batch.py`,
  `python -m jaxbc bench` as the tests run it) drop `JAX_COMPILATION_CACHE_DIR` from their
  subprocesses' environment: they always compile;
- the library never changes JAX's configuration: only this file does, for the tests.

`JAXBC_TEST_XLA_CACHE=0` turns the cache off for a run (each process compiles what it runs).
"""

import os
import shutil
import tempfile

import jax

jax.config.update("jax_enable_x64", True)

#: The variables this file exports to the run's processes (JAX reads them when imported).
CACHE_DIR = "JAX_COMPILATION_CACHE_DIR"
_MIN_TIME = "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"
#: Set by the process that made the directory (and inherited by the others): this run's cache.
_OWNER = "JAXBC_TEST_XLA_CACHE_RUN"


def _use_cache(directory: str) -> None:
    jax.config.update("jax_compilation_cache_dir", directory)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)


def pytest_configure(config):
    if os.environ.get("JAXBC_TEST_XLA_CACHE", "1") == "0":
        # off: nor this process nor any it starts reads a cache (not even one set outside)
        os.environ.pop(CACHE_DIR, None)
        jax.config.update("jax_compilation_cache_dir", None)
        return
    if os.environ.get(_OWNER) and os.environ.get(_OWNER) == os.environ.get(CACHE_DIR):
        # an xdist worker (or a nested pytest) of a run that made its cache: use it
        _use_cache(os.environ[CACHE_DIR])
        return
    directory = tempfile.mkdtemp(prefix="jaxbc-test-xla-cache-")
    config._jaxbc_xla_cache = directory
    os.environ[CACHE_DIR] = os.environ[_OWNER] = directory
    os.environ[_MIN_TIME] = "0"
    _use_cache(directory)


def pytest_unconfigure(config):
    directory = getattr(config, "_jaxbc_xla_cache", None)
    if directory is not None:
        shutil.rmtree(directory, ignore_errors=True)
