"""Choose the cheapest phi' model that meets a tolerance for one wall; export a wall's model.

``python -m jaxbc scene`` lists, for one wall (law, kinematics, ``mu``, ``e_w``), every
candidate way of computing ``phi'(r)``: Eq. 43 (``fit``), the surrogate, a wall model
(:func:`jaxbc.wall_model`) built for the tolerance, the exact closed form and quadrature. Each
gets its max relative error over ``r`` in ``[0, inf)`` against the accurate method (exact for
the rigid body with the planar step, quadrature with 32 nodes otherwise), its throughput
measured on the spot, and whether it meets the tolerance; the cheapest that does is chosen. A
candidate that does not apply to this wall is listed with the reason.

``python -m jaxbc export`` builds the wall model and writes it as Fortran (module
``jaxbc_wall``, function ``jaxbc_phip(uslip, g_theta)`` with the arguments of MFiX's
``PHIP_JJ``) and C (``double jaxbc_phip(double uslip, double g_theta)``).
"""

from __future__ import annotations

import json
import math
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

__all__ = ["add_arguments", "add_export_arguments", "execute", "execute_export", "scene"]

LAWS = ("rigid", "wu")
KINEMATICS = ("planar", "full")
#: Check grid: ``r = 0`` and a geometric grid to ``r = 1e6`` (all sliding beyond ~10).
_R_CHECK = np.concatenate([[0.0], np.geomspace(1e-4, 1e6, 500)])


def _law(name, mu, e_w):
    from jaxbc import RigidBody, WuEtAl

    return {"rigid": RigidBody, "wu": WuEtAl}[name](mu, e_w)


def _throughput(fn, n, repeats):
    r = jnp.asarray(np.random.default_rng(0).uniform(0.0, 10.0, n))
    f = jax.jit(fn)
    jax.block_until_ready(f(r))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(f(r))
        times.append(time.perf_counter() - t0)
    return n / float(np.median(times))


def scene(
    law: str = "rigid",
    *,
    kinematics: str = "planar",
    mu: float = 0.3,
    e_w: float = 0.9,
    rtol: float = 1e-10,
    n_points: int = 20_000,
    repeats: int = 3,
) -> dict:
    """Every candidate ``phi'`` model for one wall, with its error and speed; the cheapest
    that meets ``rtol`` chosen.

    Parameters
    ----------
    law : {"rigid", "wu"}
        Collision law (Eq. 15–19 or Eq. 21–26).
    kinematics : {"planar", "full"}
        With or without the planar step of Eq. 40.
    mu, e_w : float
        The wall's friction ``>= 0`` and restitution in ``[0, 1]``.
    rtol : float
        Largest acceptable relative error of ``phi'`` over ``r`` in ``[0, inf)``, ``> 0``.
    n_points, repeats : int
        Throughput measured on ``n_points`` random ``r`` in ``[0, 10]``, median of
        ``repeats`` (float64, after compilation).

    Returns
    -------
    dict
        ``{"chosen": name or None, "reference": name, "law", "kinematics", "mu", "e_w", "k",
        "rtol", "candidates": [{"method", "max_rel_error", "values_per_s", "meets",
        "reason"}, ...]}``; a candidate that does not apply has ``max_rel_error`` and
        ``values_per_s`` ``None`` and a ``reason``.

    Raises
    ------
    ValueError
        For an unknown law or kinematics, ``mu``, ``e_w`` or ``rtol`` out of range.
    """
    import jaxbc
    from jaxbc.methods import Exact, Fit, Quadrature, Surrogate

    if law not in LAWS:
        raise ValueError(f"unknown law {law!r}; choose one of: {', '.join(LAWS)}.")
    if kinematics not in KINEMATICS:
        raise ValueError(f"unknown kinematics {kinematics!r}; choose one of: planar, full.")
    if not (isinstance(rtol, (int, float)) and rtol > 0):
        raise ValueError(f"rtol must be a number > 0; got {rtol!r}.")
    wall = _law(law, mu, e_w)  # checks mu and e_w
    k = float(wall.k)
    r = jnp.asarray(_R_CHECK)
    exact_here = law == "rigid" and kinematics == "planar"
    reference_method = Exact() if exact_here else Quadrature(nodes=32)
    reference = np.asarray(
        jaxbc.effective_specularity(r, law=wall, kinematics=kinematics, method=reference_method)
    )
    ref_name = "exact" if exact_here else "quadrature (32 nodes)"

    def measure(name, fn):
        approx = np.asarray(fn(r))
        err = float(np.max(np.abs(approx / np.where(reference > 0, reference, 1.0) - 1.0)))
        return {
            "method": name,
            "max_rel_error": err,
            "values_per_s": _throughput(fn, n_points, repeats),
            "meets": bool(err <= rtol),
            "reason": None,
        }

    def skip(name, reason):
        return {
            "method": name,
            "max_rel_error": None,
            "values_per_s": None,
            "meets": False,
            "reason": reason,
        }

    candidates = []
    for name, m in (("fit (Eq. 43 + Eq. 44)", Fit()), ("surrogate", Surrogate())):
        lo, hi = m.k_range(law)
        if not m.supports(law, kinematics):
            candidates.append(skip(name, f"only for laws {list(m.laws)} with the planar step"))
        elif not lo <= k <= hi:
            candidates.append(skip(name, f"k = {k:.4g} is outside its range [{lo:g}, {hi:g}]"))
        else:
            candidates.append(
                measure(name, lambda x, m=m: jaxbc.effective_specularity(x, law=wall, method=m))
            )
    try:
        model = jaxbc.wall_model(wall, kinematics=kinematics, rtol=rtol)
    except ValueError as e:
        candidates.append(skip(f"wall model (rtol={rtol:g})", str(e)))
    else:
        name = f"wall model ({model.pieces + 1} pieces x {model.terms} terms)"
        candidates.append(measure(name, model))
    if exact_here:
        candidates.append(
            measure("exact", lambda x: jaxbc.effective_specularity(x, law=wall, method=Exact()))
        )
    else:
        candidates.append(skip("exact", "only for the rigid law with the planar step"))
    candidates.append(
        measure(
            "quadrature (24 nodes)",
            lambda x: jaxbc.effective_specularity(
                x, law=wall, kinematics=kinematics, method=Quadrature(nodes=24)
            ),
        )
    )
    meeting = [c for c in candidates if c["meets"]]
    chosen = max(meeting, key=lambda c: c["values_per_s"])["method"] if meeting else None
    return {
        "chosen": chosen,
        "reference": ref_name,
        "law": law,
        "kinematics": kinematics,
        "mu": float(mu),
        "e_w": float(e_w),
        "k": k,
        "rtol": float(rtol),
        "candidates": candidates,
    }


def _wall_arguments(parser, rtol_help):
    from jaxbc.apps.cli import _finite

    parser.add_argument(
        "--law",
        default="rigid",
        choices=LAWS,
        metavar="LAW",
        help="collision law (choices: rigid, wu; default: rigid)",
    )
    parser.add_argument(
        "--kinematics",
        default="planar",
        choices=KINEMATICS,
        metavar="KIN",
        help="with or without the planar step of Eq. 40 (choices: planar, full; default: planar)",
    )
    parser.add_argument("--mu", type=_finite, required=True, help="particle-wall friction, >= 0")
    parser.add_argument(
        "--e-w", type=_finite, required=True, help="particle-wall restitution, in [0, 1]"
    )
    parser.add_argument("--rtol", type=_finite, default=1e-10, help=rtol_help)


def add_arguments(parser) -> None:
    """The options of ``python -m jaxbc scene`` (an :class:`argparse.ArgumentParser`)."""
    _wall_arguments(parser, "relative tolerance on phi' over r in [0, inf) (default: 1e-10)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _check_wall_args(args):
    from jaxbc import RigidBody

    RigidBody(args.mu, args.e_w)  # mu >= 0, e_w in [0, 1]: ValueError naming them
    if not args.rtol > 0:
        raise ValueError(f"--rtol must be > 0; got {args.rtol!r}.")


def execute(args) -> int:
    """Run ``python -m jaxbc scene`` with parsed ``args``; returns the exit status."""
    _check_wall_args(args)
    out = scene(args.law, kinematics=args.kinematics, mu=args.mu, e_w=args.e_w, rtol=args.rtol)
    if args.json:
        print(json.dumps(out))
        return 0
    print(
        f"wall: law {out['law']}, {out['kinematics']} kinematics, mu = {out['mu']:g}, "
        f"e_w = {out['e_w']:g} (k = {out['k']:.6g}); rtol = {out['rtol']:g}; errors against "
        f"{out['reference']} over r in [0, inf)"
    )
    print(f"{'':2}{'method':<40} {'max rel. error':>14} {'values/s':>10}  meets")
    for c in out["candidates"]:
        mark = "*" if c["method"] == out["chosen"] else " "
        if c["reason"]:
            print(f"{mark} {c['method']:<40} {'-':>14} {'-':>10}  no ({c['reason']})")
        else:
            print(
                f"{mark} {c['method']:<40} {c['max_rel_error']:14.2e} "
                f"{c['values_per_s']:10.3g}  {'yes' if c['meets'] else 'no'}"
            )
    print(f"chosen (*): {out['chosen'] or 'none meets rtol'}")
    return 0


def add_export_arguments(parser) -> None:
    """The options of ``python -m jaxbc export``."""
    from pathlib import Path

    _wall_arguments(parser, "relative tolerance of the wall model (default: 1e-10)")
    parser.add_argument(
        "--fortran", type=Path, metavar="FILE", help="write the Fortran 90 module jaxbc_wall"
    )
    parser.add_argument("--c", type=Path, metavar="FILE", help="write the C function")
    parser.add_argument(
        "--json", action="store_true", help="print what was written as one JSON object"
    )


def execute_export(args) -> int:
    """Run ``python -m jaxbc export``; returns the exit status."""
    import jaxbc
    from jaxbc.apps.cli import check_writable

    _check_wall_args(args)
    if args.fortran is None and args.c is None:
        raise ValueError("give --fortran FILE and/or --c FILE.")
    for option, path in (("--fortran", args.fortran), ("--c", args.c)):
        if path is not None:
            check_writable(option, path)
    wall = _law(args.law, args.mu, args.e_w)
    model = jaxbc.wall_model(wall, kinematics=args.kinematics, rtol=args.rtol)
    written = []
    if args.fortran is not None:
        jaxbc.export.write_wall_fortran(model, args.fortran)
        written.append(str(args.fortran))
    if args.c is not None:
        jaxbc.export.write_wall_c(model, args.c)
        written.append(str(args.c))
    err = float(model.max_rel_error)
    if args.json:
        print(json.dumps({"written": written, "certified_max_rel_error": err}))
    else:
        for path in written:
            print(path)
        print(f"certified max relative error: {err:.3g} (rtol {args.rtol:g})", file=sys.stderr)
    return 0 if math.isfinite(err) else 1
