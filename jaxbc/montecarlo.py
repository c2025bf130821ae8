"""Monte Carlo estimate of the effective specularity coefficient (Eq. 35–41, docs/model.md).

Public namespace; the implementation is in `jaxbc._src.methods.montecarlo`.
"""

from jaxbc._src.methods.montecarlo import (
    effective_specularity_mc,
)

__all__ = [
    "effective_specularity_mc",
]
