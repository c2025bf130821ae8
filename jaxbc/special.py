"""Special functions the closed forms need, written for JAX where none exists.

Public namespace; the implementation is in `jaxbc._src.methods.special`.
"""

from jaxbc._src.methods.special import (
    ERFC_PIECES_RANGE,
    erf_over_x,
    erfc_pieces,
)

__all__ = [
    "ERFC_PIECES_RANGE",
    "erf_over_x",
    "erfc_pieces",
]
