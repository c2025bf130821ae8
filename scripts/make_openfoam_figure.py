"""Figure of docs/export.md: phi along the walls of OpenFOAM's L-bend with a jaxbc wall model.

Exports the rigid-body wall model (mu = 0.3, e_w = 0.2: the tutorial's restitution coefficient,
planar kinematics, rtol 1e-12) with `python -m jaxbc export --openfoam`, builds the library,
runs `reactingTwoPhaseEulerFoam/RAS/LBend` to a given time (the tutorial's adjustable step) with
`jaxbcParticleSlip`/`jaxbcParticleTheta` on the walls, and plots the `specularity` that the slip
condition wrote on each wall face against the constant 0.1 that the tutorial assumes.
Needs OpenFOAM v1912 (.ci/openfoam-setup), matplotlib and foamlib.

Run: `python scripts/make_openfoam_figure.py [--end-time 0.4] [--work DIR]` (about 5 minutes of
CPU, 20 minutes on a busy 2-core machine); writes docs/img/openfoam_lbend_phi.png and prints
what it measured.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests import openfoam_case as oc  # noqa: E402

MU = 0.3
OUT = ROOT / "docs" / "img" / "openfoam_lbend_phi.png"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--end-time", type=float, default=0.4, help="simulated time (s), the tutorial's time step"
    )
    ap.add_argument("--work", type=Path, help="working directory (default: a temporary one)")
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from foamlib import FoamFieldFile

    oc.ensure_openfoam()
    work = args.work or Path(tempfile.mkdtemp(prefix="jaxbc-openfoam-"))
    libdir = work / "jaxbc_walls"
    subprocess.run(
        [sys.executable, "-m", "jaxbc", "export", "--openfoam", str(libdir), "--law", "rigid",
         "--kinematics", "planar", "--mu", str(MU), "--e-w", str(oc.TUTORIAL_E_W),
         "--rtol", "1e-12"],
        check=True,
        cwd=ROOT,
    )  # fmt: skip
    lib = oc.build(libdir)
    case = oc.prepare(
        work / "lbend", 0, lib=lib, model="jaxbc", write_phi=True, end_time=args.end_time
    )
    oc.run(case)
    end = oc.last_time(case)
    subprocess.run(
        ["postProcess", "-case", str(case), "-func", "writeCellCentres", "-latestTime"],
        check=True,
        capture_output=True,
        env=oc.env(),
    )
    centres = FoamFieldFile(end / "C").boundary_field
    walls = oc.wall_specularity(end, f"U.{oc.PHASE}")

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.4), sharey=True)
    for patch, w in sorted(walls.items()):
        xyz = np.asarray(centres[patch]["value"], dtype=float)
        phi = w["specularity"]
        vertical = np.ptp(xyz[:, 0]) < np.ptp(xyz[:, 1])
        ax = ax1 if vertical or patch == "wall1" else ax2
        for sel, side in _sides(xyz, vertical):
            s = xyz[sel, 1] if vertical else xyz[sel, 0]
            order = np.argsort(s)
            ax.semilogy(s[order], phi[sel][order], ".-", ms=3, lw=0.8, label=f"{patch} {side}")
        print(f"{patch}: {phi.size} faces, phi in [{phi.min():.4g}, {phi.max():.4g}]")
    for ax, xlabel in ((ax1, "y (m), vertical leg"), (ax2, "x (m), horizontal leg")):
        ax.axhline(oc.TUTORIAL_PHI, color="k", ls="--", lw=1, label="tutorial: phi = 0.1")
        ax.set_xlabel(xlabel)
        ax.set_ylim(1e-4, 0.3)  # below: faces without solids (Theta ~ 0 gives phi ~ 0)
        ax.legend(fontsize=7)
    ax1.set_ylabel("phi (U.solids walls)")
    t = float(end.name)
    fig.suptitle(
        f"L-bend, t = {t:g} s: phi per wall face from the rigid-body wall model "
        f"(mu = {MU}, e_w = {oc.TUTORIAL_E_W}); below 1e-4: no solids (Theta ~ 0)",
        fontsize=9,
    )
    fig.tight_layout()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT, dpi=120)
    print(f"wrote {OUT} (case in {case})")
    return 0


def _sides(xyz, vertical):
    """Split a patch into its straight pieces (faces sharing one wall coordinate)."""
    key = np.round(xyz[:, 0] if vertical else xyz[:, 1], 9)
    for value in np.unique(key):
        sel = key == value
        if sel.sum() > 1:
            yield sel, f"({'x' if vertical else 'y'} = {value:g})"


if __name__ == "__main__":
    raise SystemExit(main())
