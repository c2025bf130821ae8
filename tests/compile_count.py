"""Count what JAX compiles inside a block, from JAX's own monitoring events.

Independent of the order of the tests (a count of events, not of notes on stderr) and of wall
clock time. A program loaded from the run's persistent compilation cache (tests/conftest.py)
counts as one compilation: JAX emits the compile event around the cache lookup
(`tests/test_compile_cache.py` checks it), so "nothing compiles" means no new program, cached
or not.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os

import jax

_COMPILE = "/jax/core/compile/backend_compile_duration"  # jax._src.dispatch.BACKEND_COMPILE_EVENT
_TRACE = "/jax/core/compile/jaxpr_trace_duration"  # jax._src.dispatch.JAXPR_TRACE_EVENT


@dataclasses.dataclass
class Count:
    count: int = 0  # XLA compilations
    traces: int = 0  # jaxprs traced


@contextlib.contextmanager
def count_compilations():
    """`with count_compilations() as c:` ... then `c.count` XLA compilations, `c.traces`
    traced jaxprs."""
    c = Count()

    def listen(event, _duration, **_):
        if event == _COMPILE:
            c.count += 1
        elif event == _TRACE:
            c.traces += 1

    jax.monitoring.register_event_duration_secs_listener(listen)
    try:
        yield c
    finally:
        jax.monitoring.unregister_event_duration_listener(listen)


def without_compilation_cache(env=None) -> dict:
    """`env` (default: this process's environment) without `JAX_COMPILATION_CACHE_DIR`.

    For a subprocess that times its own compilation (a benchmark): it reads no persistent cache.
    """
    env = dict(os.environ if env is None else env)
    env.pop("JAX_COMPILATION_CACHE_DIR", None)
    return env
