"""Single particle–wall collision laws with in-plane spin (Eq. 1–26, 33–34).

Public namespace; the implementation is in `jaxbc._src.collision`.
"""

from jaxbc._src.collision import (
    WU_NU_RANGE,
    WU_POLYNOMIAL,
    CollisionLaw,
    RigidBody,
    WuEtAl,
    k_parameter,
    resolve_law,
)

__all__ = [
    "CollisionLaw",
    "RigidBody",
    "WU_NU_RANGE",
    "WU_POLYNOMIAL",
    "WuEtAl",
    "k_parameter",
    "resolve_law",
]
