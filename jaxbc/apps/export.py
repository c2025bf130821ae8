"""`python -m jaxbc export`: build a wall's model and write it for codes that cannot call JAX.

Fortran (module `jaxbc_wall`, function `jaxbc_phip(uslip, g_theta)` with the arguments of
MFiX's `PHIP_JJ`), C (`double jaxbc_phip(double uslip, double g_theta)`) and an OpenFOAM
library of wall conditions (`--openfoam DIR`), each with the wall model's certified error.

The arguments are parsed and checked by `jaxbc.apps.cli` before this module is imported.
"""

from __future__ import annotations

import json
import sys

__all__ = ["execute"]


def execute(args) -> int:
    """Run `python -m jaxbc export` with parsed, checked `args`; returns the exit status.

    A wall model that the library refuses to build for this wall and `rtol` (`rtol` below the
    accurate method's floor, or not reached) is a usage error: the arguments ask for it.
    """
    import jaxbc
    from jaxbc.apps.arguments import PROG, build_wall_model, law_of

    wall = law_of(args.law, args.mu, args.e_w)
    model = build_wall_model(wall, args.kinematics, args.rtol, f"{PROG} export")
    written = []
    if args.openfoam is not None:
        written += [str(p) for p in jaxbc.export.write_openfoam(model, args.openfoam)]
    if args.fortran is not None:
        jaxbc.export.write_wall_fortran(model, args.fortran)
        written.append(str(args.fortran))
    if args.c is not None:
        jaxbc.export.write_wall_c(model, args.c)
        written.append(str(args.c))
    err = float(model.max_rel_error)
    if args.json:
        print(json.dumps({"written": written, "certified_max_rel_error": err}))
    else:
        for path in written:
            print(path)
    if not (args.json or args.quiet):
        print(
            f"certified max relative error: {err:.3g} (rtol {args.rtol:g}; a bound on the error "
            "against the true phi', the accurate method's own error included)",
            file=sys.stderr,
        )
    return 0
