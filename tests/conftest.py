"""Test configuration: float64 by default (float32 tests pass float32 arrays explicitly), one
persistent XLA compilation cache shared by the short-lived processes a run starts, and no
program kept in memory from one test module to the next.

The cache. A run starts many short processes besides its xdist workers: the notebook kernels,
the CLI subprocesses of `tests/test_cli.py`, the installed wheel's commands. The process that
starts the run (the xdist controller, or the only process without xdist) makes a fresh, empty
directory and exports it as `JAX_COMPILATION_CACHE_DIR` (with
`JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS=0`: every program is written) before any worker or
subprocess starts, so a program one of those processes compiled is loaded by the next. The
directory is removed when the run ends; a run never reads another run's cache.

The test processes themselves (the workers) do not read or write it: in a worker that had
compiled thousands of programs, XLA's `serialize()` of a new one aborted the process (twice
in one run, both late, "Fatal Python error: Aborted" in `put_executable_and_time`). A worker
compiles what it runs.

What the cache does not change:

- `tests/compile_count.py` counts a program loaded from the cache as a compilation (JAX emits
  its compile event around the cache lookup; `tests/test_compile_cache.py` checks it), so a
  test that asserts that nothing compiles still fails if a new program is made;
- the benchmarks that time first calls (`benchmarks/first_call.py`, `benchmarks/batch.py`,
  `python -m jaxbc bench` as the tests run it) drop `JAX_COMPILATION_CACHE_DIR` from their
  subprocesses' environment: they always compile;
- the library never changes JAX's configuration: only this file does, for the tests.

`JAXBC_TEST_XLA_CACHE=0` turns the cache off for a run (each process compiles what it runs).

Order. The modules whose tests take longest run first (`SLOW_FIRST`), the rest in their usual
order: with `-n auto --dist loadgroup` xdist hands out the ungrouped tests one by one in this
order (after the multi-test groups), so the long ones are not the last to start while the
other worker idles. Tests within a module keep their order.

Memory. JAX keeps every program it compiled for as long as the process lives: a worker that
runs half the suite grew by about 300 MB a minute, past 7 GB. After a test module, JAX's
in-memory caches are emptied when the process's resident memory is above
`JAXBC_TEST_KEEP_PROGRAMS_MB` (default 2048; 0 empties them after every module; where
`/proc/self/statm` is missing, after every module): below it, the next module reuses what this
one compiled (the library's own `jit`s and their derivatives: the Wu et al. quadrature's take
up to a minute each to compile).
"""

import gc
import os
import shutil
import tempfile

# XLA's optimisation level for the run's programs (workers and subprocesses), off unless asked:
# `JAXBC_TEST_XLA_OPT_LEVEL=0` compiles with `--xla_backend_optimization_level=0` (LLVM's
# optimisation off). Measured (2-core CPU, float64): the Wu et al. planar quadrature's
# `jit(hessian)` compiled in 31.4 s of CPU time against 41.6 s; a whole test of its eager
# Hessians, 115 s against 124 s. The tests would then check programs compiled at a lower
# level than users get. Set here, at import, before JAX starts its backend.
if os.environ.get("JAXBC_TEST_XLA_OPT_LEVEL") and "optimization_level" not in os.environ.get(
    "XLA_FLAGS", ""
):
    _level = int(os.environ["JAXBC_TEST_XLA_OPT_LEVEL"])
    os.environ["XLA_FLAGS"] = (
        os.environ.get("XLA_FLAGS", "") + f" --xla_backend_optimization_level={_level}"
    ).strip()

import jax  # noqa: E402
import pytest  # noqa: E402

jax.config.update("jax_enable_x64", True)

#: The variables this file exports to the run's processes (JAX reads them when imported).
CACHE_DIR = "JAX_COMPILATION_CACHE_DIR"
_MIN_TIME = "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"
#: Set by the process that made the directory (and inherited by the others): this run's cache.
_OWNER = "JAXBC_TEST_XLA_CACHE_RUN"


#: Resident memory (MB) above which a finished module's compiled programs are released.
KEEP_PROGRAMS_MB = float(os.environ.get("JAXBC_TEST_KEEP_PROGRAMS_MB", "2048"))


def _resident_mb() -> float:
    """This process's resident memory in MB (infinite where Linux's /proc is missing)."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
    except (OSError, ValueError, IndexError):
        return float("inf")
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_programs():
    yield
    if _resident_mb() > KEEP_PROGRAMS_MB:
        jax.clear_caches()
        gc.collect()


#: The longest modules of a full run (worker-seconds, longest first): they start first.
SLOW_FIRST = (
    "test_second_derivatives.py",
    "test_duct.py",
    "test_domain_properties.py",
    "test_hard_methods.py",
    "test_debug_modes.py",
    "test_contract.py",
    "test_dtypes_objects.py",
    "test_hard_solvers.py",
)


def pytest_collection_modifyitems(config, items):
    rank = {name: i for i, name in enumerate(SLOW_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(SLOW_FIRST)))  # stable


def pytest_configure(config):
    # this process compiles in memory only, whatever its environment says (JAX read it at import)
    jax.config.update("jax_compilation_cache_dir", None)
    if os.environ.get("JAXBC_TEST_XLA_CACHE", "1") == "0":
        # off: no process this one starts reads a cache (not even one set outside)
        os.environ.pop(CACHE_DIR, None)
        return
    if os.environ.get(_OWNER) and os.environ.get(_OWNER) == os.environ.get(CACHE_DIR):
        return  # an xdist worker (or a nested pytest) of a run that made its cache
    directory = tempfile.mkdtemp(prefix="jaxbc-test-xla-cache-")
    config._jaxbc_xla_cache = directory
    os.environ[CACHE_DIR] = os.environ[_OWNER] = directory
    os.environ[_MIN_TIME] = "0"


def pytest_unconfigure(config):
    directory = getattr(config, "_jaxbc_xla_cache", None)
    if directory is not None:
        shutil.rmtree(directory, ignore_errors=True)
