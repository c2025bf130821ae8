"""Execute the notebooks in ``notebooks/`` headless (nbclient), as CI does.

Each must run without error in a fresh kernel (the ``python3`` kernelspec that the ipykernel
wheel installs into ``sys.prefix``; created there if missing) well within a minute.
"""

import sys
import time
from pathlib import Path

import nbclient  # noqa: E402  (the notebooks extra; missing, the run fails)
import nbformat  # noqa: E402
import pytest

NOTEBOOKS = Path(__file__).parents[1] / "notebooks"
#: The notebooks this test runs (every one of them must work; none is skipped).
NAMES = [
    "collision_laws",
    "effective_specularity",
    "stress_ratio",
    "refit",
    "speed_vs_error",
    "couette",
    "riser",
]
TIME_LIMIT_S = 90  # per notebook; each takes well under a minute on a quiet 2-core CPU


@pytest.fixture(scope="module")
def kernel_name():
    from jupyter_client.kernelspec import KernelSpecManager, NoSuchKernel

    try:
        KernelSpecManager().get_kernel_spec("python3")
    except NoSuchKernel:  # pragma: no cover - the ipykernel wheel ships one in sys.prefix
        from ipykernel.kernelspec import install

        install(prefix=sys.prefix, kernel_name="python3")
    return "python3"


def test_every_notebook_is_listed():
    present = {p.stem for p in NOTEBOOKS.glob("*.ipynb")}
    assert present == set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_notebook_runs(name, kernel_name):
    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    t0 = time.perf_counter()
    client = nbclient.NotebookClient(
        nb,
        kernel_name=kernel_name,
        timeout=TIME_LIMIT_S,
        resources={"metadata": {"path": str(NOTEBOOKS)}},  # run from notebooks/, as Jupyter
    )
    client.execute()
    elapsed = time.perf_counter() - t0
    errors = [
        o
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
        if o.get("output_type") == "error"
    ]
    assert not errors
    images = sum(
        "image/png" in o.get("data", {})
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
    )
    assert images >= 1, "figures did not render"
    assert elapsed < TIME_LIMIT_S
