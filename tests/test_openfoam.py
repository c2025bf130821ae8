"""The OpenFOAM library of `python -m jaxbc export --openfoam`, built and run in OpenFOAM v1912.

For `reactingTwoPhaseEulerFoam`, the L-bend tutorial (`RAS/LBend`, 3840 cells) runs 50 fixed
steps three ways: OpenFOAM's own Johnson–Jackson conditions with the tutorial's constant
phi = 0.1; the generated `jaxbcParticleSlip`/`jaxbcParticleTheta` with
`specularityModel constant` (the same fields to 1e-12: the port is faithful); and the same
conditions with the rigid-body wall model, whose phi on every wall face must be
`jaxbc.specularity` (the exact closed form) at the slip and granular temperature of that face.
For `twoPhaseEulerFoam` (its own library), the fluidised bed with Johnson–Jackson walls, 20
steps, the same three ways with Wu et al.'s law and the full kinematics. Installs OpenFOAM
through .ci/openfoam-setup when it is missing (root, apt-get).
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import jaxbc
from jaxbc.methods import Quadrature
from tests import openfoam_case as oc

pytestmark = pytest.mark.xdist_group("openfoam")

STEPS = 50
MU = 0.3
LAW = jaxbc.RigidBody(MU, oc.TUTORIAL_E_W)  # e_w: the tutorial's restitutionCoefficient


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    oc.ensure_openfoam()
    work = tmp_path_factory.mktemp("openfoam")
    libdir = work / "jaxbc_walls"
    # the command line a user runs
    subprocess.run(
        [sys.executable, "-m", "jaxbc", "export", "--openfoam", str(libdir), "--law", "rigid",
         "--kinematics", "planar", "--mu", str(MU), "--e-w", str(oc.TUTORIAL_E_W),
         "--rtol", "1e-12"],
        check=True,
        cwd=oc.ROOT,
    )  # fmt: skip
    lib = oc.build(libdir)
    out = {}
    for name, kw in (
        ("stock", {}),
        ("constant", {"lib": lib, "model": "constant"}),
        ("model", {"lib": lib, "model": "jaxbc", "write_phi": True}),
    ):
        case = oc.prepare(work / name, STEPS, **kw)
        out[name] = (case, oc.run(case))
    return out


def test_constant_specularity_reproduces_openfoam_conditions(runs):
    stock = oc.fields(oc.last_time(runs["stock"][0]))
    ours = oc.fields(oc.last_time(runs["constant"][0]))
    assert float(oc.last_time(runs["stock"][0]).name) == pytest.approx(STEPS * 1e-4)
    assert set(stock) == set(ours) and "U.solids" in stock and "Theta.solids" in stock
    for name, arrays in stock.items():
        assert set(arrays) == set(ours[name]), name
        for part, ref in arrays.items():
            assert ours[name][part].shape == ref.shape, (name, part)
            if ref.size == 0:  # an empty patch of a surface field
                continue
            scale = max(float(np.max(np.abs(ref))), 1e-300)
            err = float(np.max(np.abs(ours[name][part] - ref))) / scale
            assert err <= 1e-12, (name, part, err)  # measured: 0 (the same arithmetic)


def test_wall_model_specularity_per_face_equals_jaxbc(runs):
    end = oc.last_time(runs["model"][0])
    n_faces = 0
    for field in (f"U.{oc.PHASE}", f"Theta.{oc.PHASE}"):
        walls = oc.wall_specularity(end, field)
        assert set(walls) == {"wall1", "wall2", "wall_merge"}, walls.keys()
        for patch, w in walls.items():
            phi = w["specularity"]
            ref = np.asarray(
                jaxbc.specularity(
                    w["specularitySlip"], w["specularityTheta"], law=LAW, method="exact"
                )
            )
            np.testing.assert_allclose(phi, ref, rtol=1e-10, atol=0, err_msg=f"{field} {patch}")
            n_faces += phi.size
        # the wall model is not the tutorial's constant: phi varies along the wall (0 where no
        # solids have arrived: Theta = 0 there)
        allphi = np.concatenate([w["specularity"] for w in walls.values()])
        assert np.ptp(allphi) > 1e-3 and np.all(allphi >= 0)
    assert n_faces == 2 * (76 + 44 + 360)


def test_wall_model_inputs_are_the_face_values(runs):
    """The slip and Theta that phi was evaluated at are the wall faces' values.

    phi is evaluated when the equations are assembled, before the step's last solve, so the
    written inputs are one solve behind the written fields: measured 3e-4 of the patch's largest
    slip and 2.3e-2 of its largest Theta (where solids arrive in the 50 steps).
    """
    end = oc.last_time(runs["model"][0])
    f = oc.fields(end)
    for field in (f"U.{oc.PHASE}", f"Theta.{oc.PHASE}"):
        for patch, w in oc.wall_specularity(end, field).items():
            # partialSlip's face values are tangential: |U| is the slip
            slip = np.linalg.norm(np.atleast_2d(f[f"U.{oc.PHASE}"][patch]), axis=-1)
            theta = np.broadcast_to(f[f"Theta.{oc.PHASE}"][patch], slip.shape)
            assert np.max(np.abs(w["specularitySlip"] - slip)) <= 1e-3 * np.max(slip)
            assert np.max(np.abs(w["specularityTheta"] - theta)) <= 5e-2 * np.max(theta)


def test_wall_model_keeps_continuity_at_constant_phi_level(runs):
    stock = oc.continuity_level(runs["stock"][1])
    model = oc.continuity_level(runs["model"][1])
    assert np.isfinite(stock) and np.isfinite(model)
    # measured: 1.86e-8 for both (the log's solids inventory, see openfoam_case)
    assert model <= 2 * stock, (model, stock)


def test_export_openfoam_refuses_a_bad_wall_before_writing(tmp_path):
    out = tmp_path / "walls"
    p = subprocess.run(
        [sys.executable, "-m", "jaxbc", "export", "--openfoam", str(out), "--law", "rigid",
         "--mu", "-1", "--e-w", "0.2"],
        capture_output=True,
        text=True,
        cwd=oc.ROOT,
    )  # fmt: skip
    assert p.returncode != 0 and "mu" in p.stderr
    assert not out.exists()


BED_STEPS = 20
BED_LAW = jaxbc.WuEtAl(MU, 0.2)


@pytest.fixture(scope="module")
def bed_runs(tmp_path_factory):
    oc.ensure_openfoam()
    work = tmp_path_factory.mktemp("openfoam_bed")
    libdir = work / "jaxbc_walls"
    subprocess.run(
        [sys.executable, "-m", "jaxbc", "export", "--openfoam", str(libdir), "--law", "wu",
         "--kinematics", "full", "--mu", str(MU), "--e-w", "0.2", "--rtol", "1e-10"],
        check=True,
        cwd=oc.ROOT,
    )  # fmt: skip
    lib = oc.build(libdir, oc.BED_SOLVER)
    out = {}
    for name, kw in (("stock", {}), ("constant", {"lib": lib, "model": "constant"}),
                     ("model", {"lib": lib, "model": "jaxbc"})):  # fmt: skip
        case = oc.prepare_bed(work / name, BED_STEPS, **kw)
        oc.run(case, oc.BED_SOLVER)
        out[name] = case
    return out


def test_two_phase_euler_foam_constant_specularity_reproduces_openfoam_conditions(bed_runs):
    stock = oc.fields(oc.last_time(bed_runs["stock"]))
    ours = oc.fields(oc.last_time(bed_runs["constant"]))
    assert float(oc.last_time(bed_runs["stock"]).name) == pytest.approx(BED_STEPS * 2e-4)
    assert set(stock) == set(ours) and "U.particles" in stock
    for name, arrays in stock.items():
        for part, ref in arrays.items():
            assert ours[name][part].shape == ref.shape, (name, part)
            if ref.size:
                err = float(np.max(np.abs(ours[name][part] - ref)))
                assert err <= 1e-12 * max(float(np.max(np.abs(ref))), 1e-300), (name, part, err)


def test_two_phase_euler_foam_wall_model_specularity_equals_jaxbc(bed_runs):
    end = oc.last_time(bed_runs["model"])
    # the wall model is certified against 32-node quadrature; 64 nodes is independent of it
    reference = Quadrature(nodes=64)
    for field in ("U.particles", "Theta.particles"):
        w = oc.wall_specularity(end, field)["walls"]
        ref = np.asarray(
            jaxbc.specularity(
                w["specularitySlip"], w["specularityTheta"], law=BED_LAW, kinematics="full",
                method=reference,
            )
        )  # fmt: skip
        # measured: 1.6e-13 (target 1e-10)
        np.testing.assert_allclose(w["specularity"], ref, rtol=1e-10, atol=0, err_msg=field)
        assert w["specularity"].size == 400 and np.ptp(w["specularity"]) > 1e-2
