"""The OpenFOAM v1912 cases of tests/test_openfoam.py and scripts/make_openfoam_figure.py.

Not a test module: helpers to install OpenFOAM (through .ci/openfoam-setup), build the library
that `jaxbc.export.write_openfoam` writes, prepare the `reactingTwoPhaseEulerFoam/RAS/LBend`
tutorial (and `twoPhaseEulerFoam/RAS/fluidisedBed` with Johnson–Jackson walls) for a fixed
number of time steps, run them and read their output with foamlib.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SETUP = ROOT / ".ci" / "openfoam-setup"
SOLVER = "reactingTwoPhaseEulerFoam"
EXAMPLES = Path("/usr/share/doc/openfoam-examples/examples/multiphase")
TUTORIAL = EXAMPLES / "reactingTwoPhaseEulerFoam/RAS/LBend"
BED = EXAMPLES / "twoPhaseEulerFoam/RAS/fluidisedBed"
BED_SOLVER = "twoPhaseEulerFoam"
# the tutorial's constant Johnson–Jackson coefficients (0/U.solids, 0/Theta.solids)
TUTORIAL_PHI = 0.1
TUTORIAL_E_W = 0.2
PHASE = "solids"


def env() -> dict[str, str]:
    """The environment of the OpenFOAM tools: Debian's `etc/bashrc` is broken, this suffices.

    `MALLOC_PERTURB_=255` makes fresh heap memory zero, so OpenFOAM's own
    `JohnsonJacksonParticleSlip` (which leaves `refValue` uninitialised in v1912) runs the same
    way every time.
    """
    e = dict(os.environ)
    e["WM_PROJECT_DIR"] = "/usr/share/openfoam"
    e["MALLOC_PERTURB_"] = "255"
    return e


def ensure_openfoam() -> None:
    """Install OpenFOAM v1912 and the headers with .ci/openfoam-setup when they are missing."""
    if shutil.which(SOLVER) is None or not TUTORIAL.is_dir():
        subprocess.run(["bash", str(SETUP)], check=True)
    if shutil.which(SOLVER) is None or not TUTORIAL.is_dir():
        raise RuntimeError(f"{SETUP} did not install {SOLVER} and the tutorials")


def build(libdir: Path, solver: str = SOLVER) -> Path:
    """Run the generated `build.sh` for `solver`; returns the library."""
    subprocess.run(["bash", str(libdir / "build.sh"), solver], check=True, env=env())
    lib = libdir / "lib" / f"libjaxbcWall-{solver}.so"
    if not lib.is_file():
        raise RuntimeError(f"build.sh wrote no {lib}")
    return lib


def _sub(path: Path, pattern: str, repl: str) -> None:
    text = path.read_text()
    new, n = re.subn(pattern, repl, text, flags=re.M)
    if n != 1:
        raise RuntimeError(f"{path}: {pattern!r} matched {n} times")
    path.write_text(new)


def prepare(
    case: Path,
    steps: int,
    *,
    lib: Path | None = None,
    model: str | None = None,
    write_phi: bool = False,
    delta_t: float = 1e-4,
    end_time: float | None = None,
) -> Path:
    """Copy the L-bend tutorial to `case`, `steps` fixed steps of `delta_t`, and mesh it.

    `end_time` given: run to it with the tutorial's own adjustable time step instead (`steps`
    and `delta_t` unused).

    `lib` given: load it and use `jaxbcParticleSlip`/`jaxbcParticleTheta` on the walls with
    `specularityModel model` (`"constant"` or `"jaxbc"`) and `writeSpecularity` as `write_phi`.
    The output is written once, at the end, uncompressed with 17 digits.
    """
    if case.exists():
        shutil.rmtree(case)
    shutil.copytree(TUTORIAL, case)
    cd = case / "system" / "controlDict"
    if end_time is None:
        control = [
            ("deltaT", f"{delta_t!r}"),
            ("endTime", f"{steps * delta_t!r}"),
            ("writeControl", "timeStep"),
            ("writeInterval", str(steps)),
            ("adjustTimeStep", "no"),
        ]
    else:
        control = [("endTime", f"{end_time!r}"), ("writeInterval", f"{end_time!r}")]
    control += [("writePrecision", "17"), ("writeCompression", "off"), ("timePrecision", "12")]
    for key, value in control:
        _sub(cd, rf"^{key}\s+[^;]*;", f"{key} {value};")
    if lib is not None:
        with cd.open("a") as fh:
            fh.write(f'\nlibs ("{lib}");\n')
        extra = f"specularityModel {model}; writeSpecularity {'yes' if write_phi else 'no'};"
        for name, old, new in (
            ("U", "JohnsonJacksonParticleSlip", "jaxbcParticleSlip"),
            ("Theta", "JohnsonJacksonParticleTheta", "jaxbcParticleTheta"),
        ):
            _sub(case / "0" / f"{name}.{PHASE}", rf"type\s+{old};", f"type {new}; {extra}")
    _tool(case, "blockMesh")
    return case


def _tool(case: Path, *cmd: str) -> str:
    proc = subprocess.run([*cmd, "-case", str(case)], capture_output=True, text=True, env=env())
    (case / f"log.{cmd[0]}").write_text(proc.stdout + proc.stderr)
    if proc.returncode != 0:
        raise RuntimeError(f"{cmd[0]} failed:\n{proc.stdout[-4000:]}{proc.stderr[-4000:]}")
    return proc.stdout


def run(case: Path, solver: str = SOLVER) -> str:
    """Run `solver` on `case`; returns its log (stdout)."""
    return _tool(case, solver)


# the L-bend's cells in blockMesh's order: the vertical leg (16 x 60, x fastest), then the
# horizontal leg (180 x 16)
_LEG = (16, 60)
_FOOT = (180, 16)


def lbend_halves() -> np.ndarray:
    """Two ranks for the L-bend, each with wall faces the solids reach in the first steps.

    The vertical leg (where the solids enter) is cut down its middle, the horizontal leg across
    its middle: rank 0 holds the leg's left half (most of `wall1`) and the foot's far half,
    rank 1 the leg's right half (`wall_merge`) and the foot's near half; 1920 cells each.
    """
    leg = (np.arange(_LEG[0] * _LEG[1]) % _LEG[0] >= _LEG[0] // 2).astype(int)
    foot = (np.arange(_FOOT[0] * _FOOT[1]) % _FOOT[0] < _FOOT[0] // 2).astype(int)
    return np.concatenate([leg, foot])


def decompose(case: Path, ranks: np.ndarray) -> None:
    """`decomposePar` with the `manual` method: cell i to processor `ranks[i]`."""
    n = int(ranks.max()) + 1
    header = "FoamFile { version 2.0; format ascii; class %s; object %s; }\n"
    (case / "constant" / "cellDecomposition").write_text(
        header % ("labelList", "cellDecomposition")
        + f"{ranks.size}\n(\n"
        + "\n".join(map(str, ranks))
        + "\n)\n"
    )
    (case / "system" / "decomposeParDict").write_text(
        header % ("dictionary", "decomposeParDict")
        + f"numberOfSubdomains {n};\nmethod manual;\n"
        + 'manualCoeffs { dataFile "cellDecomposition"; }\n'
    )
    _tool(case, "decomposePar", "-force")


def run_parallel(case: Path, ranks: int, solver: str = SOLVER) -> str:
    """`mpirun -np ranks solver -parallel` on a decomposed case, then `reconstructPar`.

    Open MPI refuses to start as root and to place more ranks than cores unless told: both are
    allowed here (CI runs as root, on as few as one core); a waiting rank yields its core
    rather than spin (the machine may be shared).
    """
    e = env()
    e.update(
        OMPI_ALLOW_RUN_AS_ROOT="1",
        OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
        OMPI_MCA_rmaps_base_oversubscribe="1",
        OMPI_MCA_mpi_yield_when_idle="1",
    )
    cmd = ["mpirun", "-np", str(ranks), solver, "-parallel", "-case", str(case)]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=e)
    (case / "log.mpirun").write_text(proc.stdout + proc.stderr)
    if proc.returncode != 0:
        raise RuntimeError(f"mpirun failed:\n{proc.stdout[-4000:]}{proc.stderr[-4000:]}")
    _tool(case, "reconstructPar", "-latestTime")
    return proc.stdout


def prepare_bed(
    case: Path, steps: int, *, lib: Path | None = None, model: str | None = None
) -> Path:
    """`twoPhaseEulerFoam/RAS/fluidisedBed` with Johnson–Jackson walls, `steps` steps of 2e-4 s.

    The tutorial's walls are no-slip with zero-gradient `Theta`; here they are OpenFOAM's
    Johnson–Jackson pair (`specularityCoefficient 0.01`, `restitutionCoefficient 0.2`) or, with
    `lib`, the jaxbc pair with `specularityModel model` and `writeSpecularity yes`.
    """
    if case.exists():
        shutil.rmtree(case)
    shutil.copytree(BED, case)
    for name in ("alpha.air", "alpha.particles"):
        (case / "0" / f"{name}.gz").unlink(missing_ok=True)
        shutil.copy(case / "0" / f"{name}.orig", case / "0" / name)
    cd = case / "system" / "controlDict"
    for key, value in (
        ("deltaT", "0.0002"),
        ("endTime", f"{steps * 2e-4!r}"),
        ("writeControl", "timeStep"),
        ("writeInterval", str(steps)),
        ("writePrecision", "17"),
        ("timePrecision", "12"),
        ("adjustTimeStep", "no"),
    ):
        _sub(cd, rf"^{key}\s+[^;]*;", f"{key} {value};")
    slip, theta, extra = "JohnsonJacksonParticleSlip", "JohnsonJacksonParticleTheta", ""
    if lib is not None:
        with cd.open("a") as fh:
            fh.write(f'\nlibs ("{lib}");\n')
        slip, theta = "jaxbcParticleSlip", "jaxbcParticleTheta"
        extra = f" specularityModel {model}; writeSpecularity yes;"
    for name, entries in (
        ("U", f"type {slip}; specularityCoefficient 0.01; value uniform (0 0 0);"),
        ("Theta", f"type {theta}; restitutionCoefficient 0.2; specularityCoefficient 0.01; "
         "value uniform 1e-4;"),
    ):  # fmt: skip
        _sub(
            case / "0" / f"{name}.particles", r"walls\s*\{[^}]*\}", f"walls {{ {entries}{extra} }}"
        )
    _tool(case, "blockMesh")
    _tool(case, "setFields")
    return case


def last_time(case: Path) -> Path:
    """The last time directory written."""
    times = [p for p in case.iterdir() if p.is_dir() and re.fullmatch(r"[0-9.e+-]+", p.name)]
    return max(times, key=lambda p: float(p.name))


def _values(v) -> np.ndarray:
    # foamlib reads an empty nonuniform list (an empty patch of a surface field) as a tuple
    if isinstance(v, tuple) and len(v) == 2 and v[0] == "nonuniform" and len(v[1]) == 0:
        return np.empty(0)
    return np.asarray(v, dtype=float)


def fields(time_dir: Path) -> dict[str, dict[str, np.ndarray]]:
    """Every field file of a time directory: `{name: {"internalField" or patch: values}}`."""
    from foamlib import FoamFieldFile

    out = {}
    for path in sorted(time_dir.iterdir()):
        if not path.is_file():
            continue
        f = FoamFieldFile(path)
        arrays = {"internalField": _values(f.internal_field)}
        for patch, entry in f.boundary_field.items():
            if "value" in entry:
                arrays[patch] = _values(entry["value"])
        out[path.name] = arrays
    return out


def patch_sizes(case: Path) -> dict[str, int]:
    """The number of faces of each patch (constant/polyMesh/boundary)."""
    from foamlib import FoamFile

    return {
        name: int(d["nFaces"]) for name, d in FoamFile(case / "constant/polyMesh/boundary")[None]
    }


def wall_specularity(time_dir: Path, field: str) -> dict[str, dict[str, np.ndarray]]:
    """The `specularity`, `specularitySlip`, `specularityTheta` entries of each wall patch.

    A `uniform` entry (OpenFOAM writes one when all faces are equal) is spread over the faces.
    """
    from foamlib import FoamFieldFile

    sizes = patch_sizes(time_dir.parent)
    f = FoamFieldFile(time_dir / field)
    out = {}
    for patch, entry in f.boundary_field.items():
        if "specularity" in entry:
            out[patch] = {
                key: np.broadcast_to(_values(entry[key]), (sizes[patch],))
                for key in ("specularity", "specularitySlip", "specularityTheta")
            }
    return out


def solids_volume(log: str) -> np.ndarray:
    """The solids volume fraction of the domain at the end of each time step (from the log)."""
    steps = log.split("\nTime = ")[1:]
    pat = re.compile(r"alpha\.solids volume fraction = ([0-9.eE+-]+)")
    return np.array([float(pat.findall(s)[-1]) for s in steps])


def continuity_level(log: str) -> float:
    """The scatter of the per-step solids inventory increments, relative to their median.

    The inlet's solids flux is fixed and no solids reach the outlet in the first steps, so each
    step adds the same solids volume: the scatter of the increments is the solver's global
    continuity error (v1912's reactingTwoPhaseEulerFoam prints none itself).
    """
    v = solids_volume(log)
    d = np.diff(v)
    med = np.median(d)
    return float(np.max(np.abs(d - med)) / abs(med))
