"""Regenerate the surrogate coefficients shipped in ``jaxbc/data/surrogate_<law>.json``.

Fits :func:`jaxbc.surrogate.surrogate_phi_prime` to the exact rigid-body ``phi'`` (and, when the
quadrature method is available, to the Wu et al. law) with :func:`jaxbc.fit.fit` (optax L-BFGS,
float64, deterministic), measures the max relative error on a dense grid and writes the JSON.

Usage: ``python scripts/make_surrogates.py [rigid] [wu] [--out DIR]`` (rigid: about 15 s;
wu: a chain of warm-started fits, :data:`WU_CHAIN`, a few minutes).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

jax.config.update("jax_enable_x64", True)  # a script: float64 for the fit

import jaxbc.quadrature  # noqa: E402, F401  (registers method="quadrature" for the Wu law)
from jaxbc.surrogate import fit_surrogate, surrogate_errors, surrogate_record  # noqa: E402

REFERENCE = {"rigid": "exact", "wu": "quadrature"}

#: Wu et al.: one fit from the fixed start does not reach the rigid law's accuracy; the shipped
#: coefficients come from this chain of warm-started fits (deterministic), each stage
#: ``(dq, da, steps, final_schedule)``: polynomial degrees in ``x`` (zero-padded from the
#: previous stage), steps per stage and the minimax schedule of the last stage.
WU_CHAIN = (
    (6, 8, 400, None),  # from the fixed start, with continuation in k_max
    (6, 8, 1000, None),
    (6, 8, 1500, None),
    (8, 10, 800, ((8.0, 800), (32.0, 800), (128.0, 800))),
    (10, 12, 1000, ((16.0, 1000), (64.0, 1000), (256.0, 1000))),
    (10, 12, 1000, ((64.0, 1000), (256.0, 1000), (1024.0, 1000))),
)


def _pad(params, dq, da):
    C = np.asarray(params["C"])
    A = np.asarray(params["A"])
    C = np.pad(C, ((0, 0), (0, dq + 1 - C.shape[1])))
    A = np.pad(A, (0, da - A.shape[0]))
    return {"A": jnp.asarray(A), "C": jnp.asarray(C)}


def _fit(law, method, progress):
    if law != "wu":
        return fit_surrogate(law, method=method, progress=progress)
    res, seconds = None, 0.0
    for i, (dq, da, steps, final) in enumerate(WU_CHAIN):
        if progress:
            progress(f"wu chain stage {i + 1}/{len(WU_CHAIN)}: dq={dq}, da={da}, {steps} steps")
        kw = dict(dq=dq, da=da, steps=steps, final_schedule=final, progress=progress)
        if res is not None:
            kw.update(init=_pad(res["params"], dq, da), continuation=())
        res = fit_surrogate(law, method=method, **kw)
        seconds += res["seconds"]
    res["seconds"] = seconds
    return res


def make(law: str, out: Path, progress=None) -> dict:
    method = REFERENCE[law]
    res = _fit(law, method, progress)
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
