"""Wall models: ``phi'(r)`` of one wall as a short piecewise Chebyshev series.

Public namespace; the implementation is in ``jaxbc._src.methods.wall_model``.
"""

from jaxbc._src.methods.wall_model import WallModel, wall_model

__all__ = ["WallModel", "wall_model"]
