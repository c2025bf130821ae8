"""The wheel works outside the checkout.

Builds the wheel from a copy of the sources (``pip wheel --no-deps``; nothing is written into
the checkout), installs it into a fresh virtual environment and runs ``python -m jaxbc`` from a
temporary directory outside the checkout, with no ``PYTHONPATH``.

Dependencies. By default the fresh environment (made without pip; this interpreter's pip
installs into it with ``--python``) sees the distributions already installed for the running
interpreter: a ``.pth`` file names this interpreter's site-packages, appended *after* the new
environment's own. The wheel is installed with ``--no-deps`` and ``pip check`` verifies that its
declared requirements are met: offline, about 15-25 s in all. Only installed distributions are
shared, not the checkout: the test environment's editable ``jaxbc`` is never imported (``.pth``
files of the shared directory are not processed, and the installed wheel comes first on
``sys.path``; checked below). Set ``JAXBC_WHEEL_TEST_ISOLATED=1`` to install the wheel and all
its dependencies from the package index into a bare environment instead (needs the network).

Building the wheel needs setuptools >= 77: the running environment's if it has it (offline),
otherwise pip fetches it from the index (build isolation; a one-off download that pip caches).
"""

from __future__ import annotations

import importlib.metadata
import json
import math
import os
import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

import pytest

from tests.compile_count import without_compilation_cache
from tests.reference.rigid_planar import phi_prime as reference_phi_prime

ROOT = Path(__file__).resolve().parents[1]
# one build per run under ``-n auto --dist loadgroup`` (plain ``-n`` may build twice)
pytestmark = pytest.mark.xdist_group("wheel")
ISOLATED = os.environ.get("JAXBC_WHEEL_TEST_ISOLATED", "") not in ("", "0")


def _clean_env() -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["PYTHONNOUSERSITE"] = "1"
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    env["JAX_PLATFORMS"] = env.get("JAX_PLATFORMS", "cpu")
    return env


def _run(cmd, *, cwd, env, timeout=300, check=True):
    p = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )
    if check and p.returncode != 0:
        raise AssertionError(
            f"{' '.join(map(str, cmd))} exited {p.returncode}\n"
            f"--- stdout\n{p.stdout[-4000:]}\n--- stderr\n{p.stderr[-4000:]}"
        )
    return p


def _setuptools_major() -> int:
    try:
        return int(importlib.metadata.version("setuptools").split(".")[0])
    except (importlib.metadata.PackageNotFoundError, ValueError):
        return 0


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """Build the wheel from a copy of what it is built from (so no build/ in the checkout)."""
    src = tmp_path_factory.mktemp("src")
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(ROOT / name, src / name)
    shutil.copytree(
        ROOT / "jaxbc", src / "jaxbc", ignore=shutil.ignore_patterns("__pycache__", "*.pyc")
    )
    out = tmp_path_factory.mktemp("dist")
    # build isolation fetches setuptools from the index; not needed where it is recent enough
    isolation = ["--no-build-isolation"] if _setuptools_major() >= 77 else []
    _run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", *isolation, "-w", out, src],
        cwd=src,
        env=_clean_env(),
    )
    (whl,) = out.glob("jaxbc-*.whl")
    return whl


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory):
    """(python of a fresh venv with the wheel installed, a work dir outside the checkout, env)."""
    base = tmp_path_factory.mktemp("venv")
    env_dir = base / "env"
    # no pip inside (ensurepip is slow): this interpreter's pip installs into it (--python)
    venv.EnvBuilder(with_pip=False, clear=True).create(env_dir)
    py = env_dir / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    pip = [sys.executable, "-m", "pip", "--python", py]
    env = _clean_env()
    if ISOLATED:
        _run([*pip, "install", "-q", wheel], cwd=base, env=env, timeout=900)
    else:
        site = _run(
            [py, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
            cwd=base,
            env=env,
        ).stdout.strip()
        shared = dict.fromkeys([sysconfig.get_path("purelib"), sysconfig.get_path("platlib")])
        (Path(site) / "zz_jaxbc_test_shared_deps.pth").write_text("\n".join(shared) + "\n")
        # --no-deps: the test environment's own (editable) jaxbc is visible as a distribution and
        # must not be considered; the wheel's requirements are checked by pip check instead.
        _run([*pip, "install", "-q", "--no-deps", wheel], cwd=base, env=env)
        p = _run([*pip, "check"], cwd=base, env=env, check=False)
        broken = [ln for ln in p.stdout.splitlines() if ln.lower().startswith("jaxbc ")]
        assert not broken, "the wheel's requirements are not met:\n" + "\n".join(broken)
    work = base / "work"
    work.mkdir()
    return py, work, env


def test_wheel_contents(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for f in (
        "jaxbc/__init__.py",
        "jaxbc/__main__.py",
        "jaxbc/py.typed",
        "jaxbc/_src/methods/exact.py",
        "jaxbc/_src/fitting/fit.py",
        "jaxbc/_src/solvers/couette.py",
        "jaxbc/apps/cli.py",
    ):
        assert f in names, f
    data = {p.name for p in (ROOT / "jaxbc" / "data").glob("*.json")}
    assert data and all(f"jaxbc/data/{d}" in names for d in data), sorted(names)
    # the OpenFOAM templates, subdirectories included
    openfoam = ROOT / "jaxbc" / "data" / "openfoam"
    templates = {p.relative_to(ROOT).as_posix() for p in openfoam.rglob("*") if p.is_file()}
    assert "jaxbc/data/openfoam/files.txt" in templates and templates <= names, sorted(names)
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert not any(n.startswith(("tests/", "benchmarks/", "scripts/", "notebooks/")) for n in names)


# run in the installed environment: import every public module and the applications, then
# report where jaxbc came from and which distributions the imported modules belong to
_IMPORT_CHECK = """
import importlib, importlib.metadata as md, importlib.resources as res, json, re, sys
def norm(n):
    return n.lower().replace("_", "-")
def requires(d):
    out = set()
    for req in md.requires(d) or []:
        if "extra ==" not in req:
            out.add(norm(re.match(r"[A-Za-z0-9._-]+", req).group(0)))
    return out
dists = md.packages_distributions()
direct = requires("jaxbc")
for top, ds in dists.items():  # the declared requirements first: what they import is theirs
    if direct & {norm(d) for d in ds} and top.isidentifier():
        importlib.import_module(top)
before = set(sys.modules)
import jaxbc
names = [n for n in jaxbc.__all__ if type(getattr(jaxbc, n)).__name__ == "module"]
for n in [*names, "methods", "apps.cli", "apps.table", "apps.scene"]:
    importlib.import_module("jaxbc." + n)
need, todo = set(direct), list(direct)
while todo:  # the requirement closure of jaxbc, extras left out
    for n in requires(todo.pop()) - need:
        need.add(n)
        todo.append(n)
used = set()
for m in set(sys.modules) - before:
    top = m.partition(".")[0]
    if top not in sys.stdlib_module_names and top in dists:
        used |= {norm(d) for d in dists[top]}
data = sorted(p.name for p in res.files("jaxbc").joinpath("data").iterdir())
extra = sorted(used - need - {"jaxbc"})
print(json.dumps({"file": jaxbc.__file__, "data": data, "undeclared": extra}))
"""


def test_imports_the_installed_package(installed):
    """jaxbc comes from the venv, ships its data, and imports nothing it does not declare."""
    py, work, env = installed
    out = json.loads(_run([py, "-c", _IMPORT_CHECK], cwd=work, env=env).stdout)
    path = Path(out["file"]).resolve()
    print("jaxbc imported from", path)
    env_dir = Path(py).parent.parent.resolve()
    assert env_dir in path.parents, (path, env_dir)
    assert ROOT.resolve() not in path.parents, path
    assert "rigid_planar_reference.json" in out["data"], out["data"]
    assert not out["undeclared"], f"imported but not required by jaxbc: {out['undeclared']}"


def test_cli_phi_json(installed):
    py, work, env = installed
    slip = 0.5
    args = ["--slip", slip, "--theta", 0.1, "--mu", 0.3, "--e-w", 0.9, "--json"]
    p = _run([py, "-m", "jaxbc", "phi", *args], cwd=work, env=env)
    out = json.loads(p.stdout)
    k = 3.5 * 0.3 * 1.9
    assert out["k"] == pytest.approx(k, rel=1e-15)
    assert out["r"] == pytest.approx(slip / math.sqrt(0.3), rel=1e-15)
    # the integral definition (Eq. 39-41) in mpmath, not the closed form the CLI evaluates
    ref = float(reference_phi_prime(out["r"], k, dps=30, derivatives=False)[0])
    assert out["phi_prime"] == pytest.approx(ref, rel=1e-13)
    assert out["phi"] == pytest.approx(ref, rel=1e-13)  # no spin: phi = phi'


def test_cli_refit(installed):
    py, work, env = installed
    p = _run([py, "-m", "jaxbc", "refit", "--no-surrogate", "--quiet"], cwd=work, env=env)
    assert "Eq. 44 coefficients" in p.stdout, p.stdout
    assert not list(work.iterdir()), "refit wrote files without being asked"


def test_cli_export_openfoam(installed, tmp_path):
    """The installed package writes the whole OpenFOAM library from its templates."""
    from jaxbc._src.fitting.openfoam import OPENFOAM_FILES

    py, _, env = installed  # not in the shared work dir: test_cli_refit checks it stays empty
    wall = ["--law", "rigid", "--kinematics", "planar", "--mu", "0.3", "--e-w", "0.2"]
    _run([py, "-m", "jaxbc", "export", "--openfoam", "walls", *wall], cwd=tmp_path, env=env)
    out = tmp_path / "walls"
    written = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert written == set(OPENFOAM_FILES)
    assert "#define JAXBC_WALL_MU 0.3\n" in (out / "jaxbcSpecularity.H").read_text()
    assert (
        "class jaxbcParticleThetaFvPatchScalarField\n"
        in (out / "jaxbcParticleTheta" / "jaxbcParticleThetaFvPatchScalarField.H").read_text()
    )
    assert os.access(out / "build.sh", os.X_OK)


def test_cli_bench_quick_json(installed):
    py, work, env = installed
    env = without_compilation_cache(env)  # it times compilation: no persistent cache
    p = _run([py, "-m", "jaxbc", "bench", "--quick", "--json"], cwd=work, env=env, timeout=600)
    json.loads(p.stdout)
