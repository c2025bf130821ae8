"""Export working expressions for codes that cannot call JAX: JSON, C, Fortran, OpenFOAM.

Public namespace; the implementation is in `jaxbc._src.fitting.export`, `wall_export` and
`openfoam`.
"""

from jaxbc._src.fitting.export import (
    eq44_c,
    eq44_fortran,
    mfix_phip0,
    surrogate_c,
    surrogate_fortran,
    to_json,
)
from jaxbc._src.fitting.openfoam import openfoam_sources, write_openfoam
from jaxbc._src.fitting.wall_export import (
    wall_c,
    wall_fortran,
    write_wall_c,
    write_wall_fortran,
)

__all__ = [
    "wall_c",
    "wall_fortran",
    "write_wall_c",
    "write_wall_fortran",
    "openfoam_sources",
    "write_openfoam",
    "eq44_c",
    "eq44_fortran",
    "mfix_phip0",
    "surrogate_c",
    "surrogate_fortran",
    "to_json",
]
