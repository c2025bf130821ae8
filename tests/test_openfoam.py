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

import os
import subprocess
import sys
from pathlib import Path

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
def lbend_lib(tmp_path_factory):
    oc.ensure_openfoam()
    libdir = tmp_path_factory.mktemp("openfoam_lib") / "jaxbc_walls"
    # the command line a user runs
    subprocess.run(
        [sys.executable, "-m", "jaxbc", "export", "--openfoam", str(libdir), "--law", "rigid",
         "--kinematics", "planar", "--mu", str(MU), "--e-w", str(oc.TUTORIAL_E_W),
         "--rtol", "1e-12"],
        check=True,
        cwd=oc.ROOT,
    )  # fmt: skip
    return oc.build(libdir)


@pytest.fixture(scope="module")
def runs(lbend_lib, tmp_path_factory):
    work = tmp_path_factory.mktemp("openfoam")
    out = {}
    for name, kw in (
        ("stock", {}),
        ("constant", {"lib": lbend_lib, "model": "constant"}),
        ("model", {"lib": lbend_lib, "model": "jaxbc", "write_phi": True}),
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


RANKS = 2


@pytest.fixture(scope="module")
def parallel_runs(lbend_lib, tmp_path_factory):
    """The stock and the wall-model L-bend of `runs`, decomposed, run on 2 ranks, reconstructed."""
    work = tmp_path_factory.mktemp("openfoam_parallel")
    out = {}
    for name, kw in (
        ("stock", {}),
        ("model", {"lib": lbend_lib, "model": "jaxbc", "write_phi": True}),
    ):
        case = oc.prepare(work / name, STEPS, **kw)
        oc.decompose(case, oc.lbend_halves())
        oc.run_parallel(case, RANKS)
        out[name] = case
    return out


def test_parallel_wall_model_specularity_per_face_on_each_rank_equals_jaxbc(runs, parallel_runs):
    case = parallel_runs["model"]
    procs = sorted(p.name for p in case.glob("processor*"))
    assert procs == [f"processor{i}" for i in range(RANKS)]
    serial_sizes = oc.patch_sizes(runs["model"][0])
    for field in (f"U.{oc.PHASE}", f"Theta.{oc.PHASE}"):
        faces = dict.fromkeys(("wall1", "wall2", "wall_merge"), 0)
        for proc in procs:
            end = oc.last_time(case / proc)
            assert float(end.name) == pytest.approx(STEPS * 1e-4)
            walls = oc.wall_specularity(end, field)
            assert set(walls) == set(faces), (proc, walls.keys())
            for patch, w in walls.items():
                ref = np.asarray(
                    jaxbc.specularity(
                        w["specularitySlip"], w["specularityTheta"], law=LAW, method="exact"
                    )
                )
                # measured: 2.7e-15
                np.testing.assert_allclose(
                    w["specularity"], ref, rtol=1e-10, atol=0, err_msg=f"{proc} {field} {patch}"
                )
                faces[patch] += w["specularity"].size
            # each rank holds walls the solids have reached: phi varies there, not only 0
            allphi = np.concatenate([w["specularity"] for w in walls.values()])
            assert np.ptp(allphi) > 1e-3 and np.all(allphi >= 0), (proc, field)
        # every wall face is on exactly one rank
        assert faces == {p: serial_sizes[p] for p in faces}, (field, faces)


def _serial_parallel_difference(serial, parallel) -> dict[str, float]:
    """Per field: the largest difference, internal and on every patch, relative to the field's
    largest magnitude (the fluxes at walls are 0 up to rounding: relative to themselves they
    would compare rounding)."""
    a, b = oc.fields(oc.last_time(serial)), oc.fields(oc.last_time(parallel))
    assert set(a) == set(b) and "U.solids" in a
    out = {}
    for name, parts in a.items():
        assert set(parts) == set(b[name]), name
        scale = max((float(np.max(np.abs(v))) for v in parts.values() if v.size), default=0.0)
        diff = max(float(np.max(np.abs(b[name][p] - v), initial=0.0)) for p, v in parts.items())
        out[name] = diff / max(scale, 1e-300)
    return out


def test_parallel_reconstructed_fields_match_serial_as_openfoam_conditions_do(runs, parallel_runs):
    """Serial and parallel runs differ by the linear solvers' tolerances (another order of
    summation, other preconditioners per rank); with the wall model the difference is judged
    against the one OpenFOAM's own conditions show between their serial and parallel runs."""
    for name in ("stock", "model"):
        assert float(oc.last_time(parallel_runs[name]).name) == pytest.approx(STEPS * 1e-4)
    stock = _serial_parallel_difference(runs["stock"][0], parallel_runs["stock"])
    model = _serial_parallel_difference(runs["model"][0], parallel_runs["model"])
    assert set(stock) == set(model)
    for name, ref in stock.items():
        # measured: the same to 4% in every field but U.solids (1.1e-8 against 2.8e-9: phi
        # follows the wall's slip and Theta); the largest, k.gas and epsilon.gas, 1e-3 for both
        assert model[name] <= 10 * ref + 1e-14, (name, model[name], ref)


def test_build_sh_changes_no_package_source_unless_asked(tmp_path):
    """Without a deb-src entry (apt-get source fails) build.sh prints the command that adds one
    (`--add-deb-src`) and stops: no apt-get update, nothing written under /etc/apt."""
    libdir = tmp_path / "walls"
    jaxbc.export.write_openfoam(jaxbc.wall_model(LAW, kinematics="planar"), libdir)
    fake = tmp_path / "bin"
    fake.mkdir()
    (fake / "apt-get").write_text(
        '#!/bin/sh\necho "$*" >> "$APT_LOG"\n'
        "echo \"E: You must put some 'deb-src' URIs in your sources.list\" >&2\nexit 100\n"
    )
    (fake / "apt-get").chmod(0o755)
    apt_log = tmp_path / "apt.log"
    sources = sorted(Path("/etc/apt").rglob("*"))
    env = {
        **oc.env(),
        "PATH": f"{fake}:{os.environ['PATH']}",
        "APT_LOG": str(apt_log),
        "JAXBC_FOAM_CACHE": str(tmp_path / "cache"),
    }
    env.pop("FOAM_SRC_TREE", None)
    p = subprocess.run(
        ["bash", str(libdir / "build.sh"), "reactingTwoPhaseEulerFoam"],
        capture_output=True, text=True, env=env,
    )  # fmt: skip
    assert p.returncode == 1, p.stderr
    assert "deb-src" in p.stderr and "Nothing was changed" in p.stderr
    assert f"{libdir}/build.sh --add-deb-src reactingTwoPhaseEulerFoam" in p.stderr
    assert apt_log.read_text().splitlines() == ["source --download-only openfoam"]
    assert sorted(Path("/etc/apt").rglob("*")) == sources
    assert not (libdir / "lib").exists()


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
