"""`python -m jaxbc export`: every planned output checked before anything is written (issue 23).

The refusals run with JAX unimportable (`blocked`): the checks come before JAX, print one line
naming the subcommand, exit 2 and leave the file system as it was. The reference for what the
OpenFOAM export writes is the directory listing after a successful run.
"""

from pathlib import Path

import pytest

from jaxbc.apps import arguments
from tests.test_cli import one_error_line, run_cli

WALL = ("export", "--mu", "0.3", "--e-w", "0.9", "--rtol", "1e-6")
NO_JAX = ("jax", "jaxlib")


def _tree(root: Path) -> dict:
    """Every path under `root`, relative, with a file's contents (a directory: `None`)."""
    return {
        str(p.relative_to(root)): (None if p.is_dir() else p.read_bytes())
        for p in sorted(root.rglob("*"))
    }


def _refused(tmp_path, *args):
    before = _tree(tmp_path)
    err = one_error_line(run_cli(*WALL, *args, blocked=NO_JAX, cwd=tmp_path))
    assert err.startswith("python -m jaxbc export: error: "), err
    assert _tree(tmp_path) == before  # nothing written, nothing created
    return err


def test_cli_export_paths_file_where_openfoam_needs_a_directory(tmp_path):
    # issue 23: DIR/Make a file ended in a FileExistsError traceback with four partial outputs
    (tmp_path / "D").mkdir()
    (tmp_path / "D" / "Make").write_text("mine")
    err = _refused(tmp_path, "--openfoam", "D")
    assert "D/Make exists and is not a directory" in err


def test_cli_export_paths_file_above_an_openfoam_subdirectory(tmp_path):
    (tmp_path / "D").mkdir()
    (tmp_path / "D" / "jaxbcParticleSlip").write_text("mine")
    err = _refused(tmp_path, "--openfoam", "D")
    assert "D/jaxbcParticleSlip exists and is not a directory" in err


def test_cli_export_paths_directory_where_openfoam_writes_a_file(tmp_path):
    (tmp_path / "D" / "README.md").mkdir(parents=True)
    err = _refused(tmp_path, "--openfoam", "D")
    assert "D/README.md: is a directory, not a file" in err


def test_cli_export_paths_c_on_an_openfoam_file(tmp_path):
    # issue 23: the same file written twice, exit 0, where two outputs on one path are refused
    err = _refused(tmp_path, "--openfoam", "D", "--c", "D/jaxbc_wall.c")
    assert "--c and --openfoam name the same file" in err
    assert not (tmp_path / "D").exists()


def test_cli_export_paths_fortran_on_an_openfoam_file_through_dotdot(tmp_path):
    (tmp_path / "D" / "Make").mkdir(parents=True)
    err = _refused(tmp_path, "--openfoam", "D", "--fortran", "D/Make/../build.sh")
    assert "name the same file" in err


@pytest.mark.parametrize("target", ["D/Make", "D"])
def test_cli_export_paths_file_on_an_openfoam_directory(tmp_path, target):
    err = _refused(tmp_path, "--openfoam", "D", "--c", target)
    assert f"--c {target}: --openfoam needs it as a directory" in err
    assert not (tmp_path / "D").exists()


def test_cli_export_paths_file_names_agree_with_the_library():
    # the CLI reads the OpenFOAM file list without importing JAX: the files the library writes
    import jaxbc
    from jaxbc._src.fitting.openfoam import openfoam_sources

    model = jaxbc.wall_model(jaxbc.RigidBody(0.3, 0.2), kinematics="planar")
    assert arguments.OPENFOAM_FILES == tuple(openfoam_sources(model))


def test_cli_export_paths_beside_the_openfoam_files(tmp_path):
    # a file of one's own inside the directory the export creates is no collision
    res = run_cli(*WALL, "--openfoam", "G", "--c", "G/other.c", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    files = {str(p.relative_to(tmp_path / "G")) for p in (tmp_path / "G").rglob("*") if p.is_file()}
    assert files == {*arguments.OPENFOAM_FILES, "other.c"}
    assert res.stdout.split() == [f"G/{f}" for f in arguments.OPENFOAM_FILES] + ["G/other.c"]


def test_cli_export_paths_write_openfoam_checks_first(tmp_path):
    # the library's own writer: NotADirectoryError naming the path, and no partial output
    import jaxbc

    (tmp_path / "Make").write_text("mine")
    model = jaxbc.wall_model(jaxbc.RigidBody(0.3, 0.9), rtol=1e-6)
    with pytest.raises(NotADirectoryError, match="Make"):
        jaxbc.export.write_openfoam(model, tmp_path)
    assert _tree(tmp_path) == {"Make": b"mine"}
    (tmp_path / "Make").unlink()
    (tmp_path / "build.sh").mkdir()
    with pytest.raises(IsADirectoryError, match="build.sh"):
        jaxbc.export.write_openfoam(model, tmp_path)
    assert _tree(tmp_path) == {"build.sh": None}
