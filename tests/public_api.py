"""The public modules of jaxbc, from its own namespace (what the docs and docstring tests cover)."""

import inspect

import jaxbc

#: Every module named in ``jaxbc.__all__``.
PUBLIC_MODULES = tuple(sorted(n for n in jaxbc.__all__ if inspect.ismodule(getattr(jaxbc, n))))
