"""Execute the notebooks in `notebooks/` in place, so that the site shows their outputs.

The documentation site renders the notebooks as committed (`execute: false` in `mkdocs.yml`),
so the committed notebooks carry their outputs and figures. Run this after any change to the
library or to a notebook, then commit the notebooks::

    python scripts/execute_notebooks.py             # every notebook
    python scripts/execute_notebooks.py couette     # some of them, by name

`tests/test_notebooks.py` executes each notebook afresh and fails when the committed outputs
no longer match the fresh run (text and numbers; figures present), naming this script.

What is written is made reproducible: a fresh kernel per notebook, run from `notebooks/`
(as Jupyter does); execution counts 1, 2, ... in cell order; no timing or kernel-version
metadata; PNG figures at 100 dpi, re-encoded with a 256-colour palette (a tenth of the size of
matplotlib's default output for line plots).
"""

from __future__ import annotations

import argparse
import base64
import io
import sys
import time
from pathlib import Path

import nbclient
import nbformat

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
#: Per-cell limit, seconds: the slowest cell takes about a minute on a quiet 2-core machine;
#: ten times that leaves room for a machine under three times its load.
CELL_TIMEOUT_S = 600
#: Figures' resolution: enough to read the plots on the site, small in the repository.
DPI = 100
KERNEL = "python3"
#: Run in the kernel before the first cell (not stored): small, reproducible figures.
_SETUP = f"""
import matplotlib
matplotlib.rcParams.update({{"figure.dpi": {DPI}, "savefig.dpi": {DPI},
                            "svg.hashsalt": "jaxbc"}})
"""


def kernel_name() -> str:
    """The `python3` kernelspec of this interpreter (created in `sys.prefix` if missing)."""
    from jupyter_client.kernelspec import KernelSpecManager, NoSuchKernel

    try:
        KernelSpecManager().get_kernel_spec(KERNEL)
    except NoSuchKernel:  # the ipykernel wheel ships one in sys.prefix; a bare venv may not
        from ipykernel.kernelspec import install

        install(prefix=sys.prefix, kernel_name=KERNEL)
    return KERNEL


def _small_png(data: str) -> str:
    """Re-encode a base64 PNG with an adaptive 256-colour palette (lossless for line plots)."""
    try:
        from PIL import Image
    except ImportError:  # Pillow comes with matplotlib; without it, keep the figure as is
        return data
    raw = base64.b64decode(data)
    img = Image.open(io.BytesIO(raw))
    if img.mode in ("RGBA", "LA"):
        background = Image.new("RGB", img.size, (255, 255, 255))
        background.paste(img, mask=img.getchannel("A"))
        img = background
    img = img.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=0)
    out = io.BytesIO()
    img.save(out, format="PNG", optimize=True)  # no timestamps or text chunks: reproducible
    small = out.getvalue()
    return base64.b64encode(small if len(small) < len(raw) else raw).decode("ascii")


def tidy(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """Strip what changes from run to run without changing what the reader sees."""
    nb.metadata = nbformat.from_dict(
        {
            "kernelspec": {"display_name": "Python 3", "language": "python", "name": KERNEL},
            "language_info": {"name": "python"},
        }
    )
    count = 0
    for cell in nb.cells:
        cell.metadata.pop("execution", None)
        cell.metadata.pop("ExecuteTime", None)
        if cell.cell_type != "code":
            continue
        count += 1
        cell.execution_count = count
        merged = []  # consecutive writes to one stream as one output, as Jupyter shows them
        for out in cell.get("outputs", []):
            if merged and out.output_type == "stream" and merged[-1].output_type == "stream":
                if merged[-1].name == out.name:
                    merged[-1].text += out.text
                    continue
            merged.append(out)
        cell.outputs = merged
        for out in cell.outputs:
            if "execution_count" in out:
                out.execution_count = count
            data = out.get("data", {})
            if "image/png" in data:
                data["image/png"] = _small_png(data["image/png"])
            out.get("metadata", {}).pop("needs_background", None)
    return nb


def execute(nb: nbformat.NotebookNode, timeout: int = CELL_TIMEOUT_S) -> nbformat.NotebookNode:
    """Execute `nb` in place in a fresh kernel, from `notebooks/`; return it tidied."""
    client = nbclient.NotebookClient(
        nb,
        kernel_name=kernel_name(),
        timeout=timeout,
        record_timing=False,
        resources={"metadata": {"path": str(NOTEBOOKS)}},
    )
    # a hidden first cell: figure settings, not part of the notebook
    nb.cells.insert(0, nbformat.v4.new_code_cell(_SETUP))
    try:
        client.execute()
    finally:
        del nb.cells[0]
    return tidy(nb)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", help="notebook names (default: all)")
    args = parser.parse_args(argv)
    paths = sorted(NOTEBOOKS.glob("*.ipynb"))
    if args.names:
        paths = [NOTEBOOKS / f"{n.removesuffix('.ipynb')}.ipynb" for n in args.names]
        missing = [p.name for p in paths if not p.exists()]
        if missing:
            parser.error(f"no such notebook in notebooks/: {', '.join(missing)}")
    for path in paths:
        t0 = time.perf_counter()
        nb = execute(nbformat.read(path, as_version=4))
        nbformat.write(nb, path)
        print(f"{path.relative_to(ROOT)}: executed in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
