"""Regenerate jaxbc/data/rigid_planar_reference.json (mpmath, 40 digits; a few minutes).

Usage: python scripts/make_reference_tables.py
"""

from __future__ import annotations

import json
import pathlib
import sys
from concurrent.futures import ProcessPoolExecutor

import mpmath as mp

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.reference.rigid_planar import phi_prime  # noqa: E402

R_GRID = [
    "0",
    "1e-8",
    "1e-4",
    "0.01",
    "0.1",
    "0.3",
    "0.5",
    "1",
    "2",
    "5",
    "10",
    "30",
    "100",
    "1000",
]
K_GRID = ["1e-4", "0.01", "0.1", "0.5", "0.95", "1", "1.5", "3", "7", "10", "30", "100", "1000"]


def _row(rk):
    r, k = rk
    val, dr, dk = phi_prime(r, k)
    s = lambda x: mp.nstr(x, 32)  # noqa: E731  (str() would round to the default 15 digits)
    return {"r": r, "k": k, "phi": s(val), "dphi_dr": s(dr), "dphi_dk": s(dk)}


def main():
    pairs = [(r, k) for r in R_GRID for k in K_GRID]
    with ProcessPoolExecutor() as pool:
        rows = list(pool.map(_row, pairs))
    out = ROOT / "jaxbc" / "data" / "rigid_planar_reference.json"
    doc = {
        "what": "phi'(r,k) rigid body, planar step, and its partial derivatives",
        "source": "integral definition (docs/model.md Eq. 39-41), mpmath 40 digits",
        "script": "scripts/make_reference_tables.py",
        "rows": rows,
    }
    out.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {len(rows)} rows to {out}")


if __name__ == "__main__":
    main()
