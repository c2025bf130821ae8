"""A persistent compilation cache, turned on by the user: compiled programs kept across
processes, so a second process runs a solve it has compiled before in a fraction of the first
call (docs/solvers.md gives the figures)."""

from __future__ import annotations

import os

__all__ = ["enable_compilation_cache"]


def enable_compilation_cache(path: str | os.PathLike) -> None:
    """Keep every program JAX compiles from now on in the directory `path`, and load it from
    there in later processes instead of compiling it again.

    This sets JAX's global configuration, only when called (jaxbc never changes it on its
    own): `jax_compilation_cache_dir = path`, with no minimum compile time or size, so that
    the solvers' and wall models' programs, most of which compile in under the 1 s JAX
    requires by default, are kept too. It takes effect even after earlier compilations in
    the process. Equivalent to setting `JAX_COMPILATION_CACHE_DIR`,
    `JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS=0` and
    `JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES=0` in the environment before starting Python.
    The cache is trusted code: give it a directory only you can write to.

    Parameters
    ----------
    path : str or os.PathLike
        The cache directory; created if missing. Programs are keyed by their content, JAX
        version and backend, so one directory serves any number of processes and versions.

    Raises
    ------
    ValueError
        If `path` is empty.
    OSError
        If the directory cannot be created.
    """
    path = os.fspath(path)
    if not path:
        raise ValueError("path must name a directory; got an empty path.")
    os.makedirs(path, exist_ok=True)
    import jax
    from jax.experimental.compilation_cache import compilation_cache as cc

    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    cc.set_cache_dir(path)
    cc.reset_cache()  # re-read the setting even if this process has compiled before
