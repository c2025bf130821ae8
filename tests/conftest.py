"""Test configuration: float64 by default (float32 tests pass float32 arrays explicitly)."""

import jax

jax.config.update("jax_enable_x64", True)
