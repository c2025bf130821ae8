"""Write an OpenFOAM (v1912) library whose Johnson–Jackson walls take phi from a jaxbc wall model.

The library has two patch fields, `jaxbcParticleSlip` (particle velocity) and
`jaxbcParticleTheta` (granular temperature). They read the entries of OpenFOAM's
`JohnsonJacksonParticleSlip` and `JohnsonJacksonParticleTheta` and use the same formulas, except
that the constant `specularityCoefficient` is replaced, face by face and at every update, by the
wall model's `phi = phi'(r)`, `r = u_sl / sqrt(3 Theta)` (Li & Benyahia 2012, Eq. 41 without the
spin correction: the same phi as `jaxbc.specularity(u_sl, Theta, law=...)`). The C function that
evaluates the wall model is the one `jaxbc.export.wall_c` writes.

`write_openfoam` writes the sources, `Make/files` and `Make/options` (for `wmake`), `build.sh`
(a direct `g++` build against the Debian/Ubuntu packages, one library per solver) and a README,
from the templates in `jaxbc/data/openfoam/` (`files.txt` there lists them). Both patch fields'
headers come from one template, `jaxbcParticleField.H`, filled in with the field's type, its
OpenFOAM base condition and its own members (`_FIELDS`).

Licence: the C++ templates derive from OpenFOAM's Johnson–Jackson conditions and are, with the
files written from them, under GPL-3.0-or-later (LICENSE, LICENSE-GPL-3.0); the rest of jaxbc
is BSD-3-Clause.
"""

from __future__ import annotations

import errno
import os
import stat
from importlib import resources
from pathlib import Path
from string import Template

import numpy as np

from jaxbc._src.fitting.wall_export import wall_c
from jaxbc._src.methods import wall_model as _wm

__all__ = ["OPENFOAM_FILES", "SOLVERS", "openfoam_sources", "write_openfoam"]

#: the solvers a library is built for (one library each: each solver has its own `twoPhaseSystem`)
SOLVERS = ("twoPhaseEulerFoam", "reactingTwoPhaseEulerFoam")

_TEMPLATES = resources.files("jaxbc") / "data" / "openfoam"


def _read(name: str) -> str:
    return (_TEMPLATES / name).read_text(encoding="utf-8")


def _manifest() -> tuple[tuple[str, str, str], ...]:
    """`(file, source, how)` of each line of `files.txt` (see there)."""
    rows = []
    for line in _read("files.txt").splitlines():
        if line.strip() and not line.startswith("#"):
            out, source, how = line.split()
            if how not in ("wall_c", "template", "copy"):
                raise ValueError(f"files.txt: {out} is written as {how!r}")
            rows.append((out, source, how))
    return tuple(rows)


_MANIFEST = _manifest()

#: The files of the OpenFOAM library, relative to its directory (:func:`openfoam_sources`).
OPENFOAM_FILES = tuple(out for out, _, _ in _MANIFEST)


def _field(field: str, type_: str, base: str, members: str) -> dict[str, str]:
    """What `jaxbcParticleField.H` needs of one patch field: OpenFOAM's
    `JohnsonJacksonParticle<field>` with phi from the wall model, derived from the `<base>`
    condition of `type_` values, with its own `members` (C++ declarations) besides the shared."""
    patch = f"FvPatch{type_.capitalize()}Field"
    return {
        "name": f"jaxbcParticle{field}",
        "upstream": f"JohnsonJacksonParticle{field}",
        "class": f"jaxbcParticle{field}{patch}",
        "base": f"{base}{patch}",
        "base_header": f"{base}FvPatchFields.H",
        "patch_field": f"fv{patch[2:]}",
        "type": type_,
        "members": members,
    }


#: the patch fields, by their directory
_FIELDS = {
    "jaxbcParticleSlip": _field("Slip", "vector", "partialSlip", ""),
    "jaxbcParticleTheta": _field(
        "Theta",
        "scalar",
        "mixed",
        "        //- Particle-wall restitution coefficient\n"
        "        dimensionedScalar restitutionCoefficient_;\n\n",
    ),
}


def _literal(x: float) -> str:
    return repr(float(x))


def _model_info(model) -> list[str]:
    law = model.law
    return [
        f"law: {_wm._law_name(law)}; kinematics: {model.kinematics}",
        f"mu = {float(np.asarray(law.mu))!r}, e_w = {float(np.asarray(law.e_w))!r}, "
        f"k = {float(np.asarray(_wm._k(law))):.6g}",  # derived: rounded
        f"rtol = {model.rtol:g}",
        *_wm.certificate_lines(model),
    ]


def openfoam_sources(model) -> dict[str, str]:
    """The files of the OpenFOAM library for one wall, as a mapping relative path -> text.

    Parameters
    ----------
    model : WallModel
        One wall's model from `jaxbc.wall_model` (a single law, concrete fields), as for
        `jaxbc.export.wall_c`.

    Returns
    -------
    dict of str to str
        `jaxbc_wall.c` (from `jaxbc.export.wall_c`), `jaxbcSpecularity.H`, the patch
        fields `jaxbcParticleSlip/jaxbcParticleSlipFvPatchVectorField.{H,C}` and
        `jaxbcParticleTheta/jaxbcParticleThetaFvPatchScalarField.{H,C}`, `Make/files`,
        `Make/options`, `build.sh` and `README.md`.

    Raises
    ------
    ValueError, TypeError, AttributeError
        As for `jaxbc.export.wall_c`.
    """
    c_src = wall_c(model)
    info = _model_info(model)
    law = model.law
    common = {
        "banner": Template(_read("banner.txt")).substitute(info="\n".join("  " + s for s in info)),
        "mu": _literal(np.asarray(law.mu)),
        "e_w": _literal(np.asarray(law.e_w)),
        "info": "\n".join("- " + s for s in info),
    }
    files = {}
    for out, source, how in _MANIFEST:
        if how == "wall_c":
            files[out] = c_src
        elif how == "copy":
            files[out] = _read(source)
        else:
            field = _FIELDS.get(Path(out).parent.name, {})
            files[out] = Template(_read(source)).substitute(common, **field)
    return files


def _check_tree(root: Path, rels) -> None:
    """Raise `OSError` naming the path if a file stands where one of the library's directories
    must be, or a directory where one of its files must be: before any file is written."""
    for rel in rels:
        path = root / rel
        for parent in path.parents[: len(Path(rel).parts)]:  # its directories, root included
            if parent.exists() and not parent.is_dir():
                raise NotADirectoryError(
                    errno.ENOTDIR, f"exists and is not a directory (needed for {rel})", str(parent)
                )
        if path.is_dir():
            raise IsADirectoryError(errno.EISDIR, "is a directory, not a file", str(path))


def write_openfoam(model, directory: str | os.PathLike) -> list[Path]:
    """Write the OpenFOAM library source for one wall into `directory`.

    The patch fields `jaxbcParticleSlip` and `jaxbcParticleTheta` are OpenFOAM v1912's
    `JohnsonJacksonParticleSlip` and `JohnsonJacksonParticleTheta` (Johnson & Jackson 1987;
    Li & Benyahia 2012, Eq. 27–31) with `specularityCoefficient` replaced per face by the wall
    model's `phi = phi'(r)`, `r = u_sl / sqrt(3 Theta)` (Eq. 41; as
    `jaxbc.specularity(u_sl, Theta, law=model.law, kinematics=model.kinematics)`), from the
    face's tangential slip and granular temperature. `build.sh` in `directory` compiles them.

    Parameters
    ----------
    model : WallModel
        As for `openfoam_sources`.
    directory : str or os.PathLike
        Created if missing (with parents); files of the same names are overwritten.
        Every path is checked before any file is written.

    Returns
    -------
    list of pathlib.Path
        The files written (`build.sh` executable).

    Raises
    ------
    ValueError, TypeError, AttributeError
        As for `openfoam_sources`; then nothing is written.
    OSError
        If `directory` cannot be created or written; `NotADirectoryError` if a file stands
        where one of its directories must be (`directory/Make` a file),
        `IsADirectoryError` if a directory stands where one of its files must be (then
        nothing is written).
    """
    files = openfoam_sources(model)
    root = Path(directory)
    _check_tree(root, files)
    written = []
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        written.append(path)
    build = root / "build.sh"
    build.chmod(build.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return written
