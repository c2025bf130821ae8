"""Single particle–wall collision laws with in-plane spin (Eq. 1–26, 33–34).

Public namespace; the implementation is in ``jaxbc._src.collision``.
"""

from jaxbc._src.collision import (
    CollisionLaw,
    RigidBody,
    WuEtAl,
    k_parameter,
)

__all__ = [
    "CollisionLaw",
    "RigidBody",
    "WuEtAl",
    "k_parameter",
]
