"""Regenerate the surrogate coefficients shipped in ``jaxbc/data/surrogate_<law>.json``.

Fits :func:`jaxbc.surrogate.surrogate_phi_prime` to the exact rigid-body ``phi'`` (and, when the
quadrature method is available, to the Wu et al. law) with :func:`jaxbc.fit.fit` (optax L-BFGS,
float64, deterministic), measures the max relative error on a dense grid and writes the JSON.

Usage: ``python scripts/make_surrogates.py [rigid] [wu] [--out DIR]`` (rigid: about 15 s;
wu: a chain of warm-started fits, ``jaxbc.surrogate.FIT_CHAINS["wu"]``, a few minutes).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import jax

jax.config.update("jax_enable_x64", True)  # a script: float64 for the fit

from jaxbc.surrogate import (  # noqa: E402
    fit_surrogate_shipped,
    surrogate_errors,
    surrogate_record,
)

REFERENCE = {"rigid": "exact", "wu": "quadrature"}


def make(law: str, out: Path, progress=None) -> dict:
    method = REFERENCE[law]
    res = fit_surrogate_shipped(law, method=method, progress=progress)
    errs = surrogate_errors(res["params"], law=law, method=method)
    rec = surrogate_record(res, errs)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"surrogate_{law}.json").write_text(json.dumps(rec, indent=1) + "\n")
    return rec


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("laws", nargs="*", default=["rigid"], choices=sorted(REFERENCE))
    ap.add_argument("--out", type=Path, default=Path(__file__).parents[1] / "jaxbc" / "data")
    args = ap.parse_args(argv)
    for law in args.laws:
        t0 = time.perf_counter()
        rec = make(law, args.out, progress=lambda s: print(s, file=sys.stderr, flush=True))
        print(f"{law}: {json.dumps(rec['max_rel_error'])} ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
