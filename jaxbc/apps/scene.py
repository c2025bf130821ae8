"""Choose the cheapest `phi'` model that meets a tolerance for one wall; write a wall's model.

`python -m jaxbc scene` lists, for one wall (law, kinematics, `mu`, `e_w`), every
candidate way of computing `phi'(r)`: Eq. 43 (`fit`), the surrogate, a wall model
(`jaxbc.wall_model`) built for the tolerance, the exact closed form and quadrature. Each
gets a bound on its max relative error over `r` in `[0, inf)` against the true `phi'`: its
deviation from the reference (exact for the rigid body with the planar step, quadrature with
32 nodes otherwise) plus the reference's own error bound, measured against mpmath
(`jaxbc._src.methods.wall_model.REFERENCE_ERRORS`); its throughput measured on the spot, and
whether it meets the tolerance; the cheapest that does is chosen. No method can promise less
than that bound, the measured floor: a tolerance below it is met by none, and the output says
so (exit status 0: the listing is still the answer). A
candidate that does not apply to this wall is listed with the reason. For a frictionless wall
(`k = 0`) `phi'` is exactly 0 for every `r` (Eq. 39): an error there is the absolute value a
method returns.

`python -m jaxbc export` (:mod:`jaxbc.apps.export`) writes the wall model chosen here.

The arguments are parsed and checked by `jaxbc.apps.cli` before this module is imported.
"""

from __future__ import annotations

import json
import math
import time

import numpy as np

from jaxbc._src.kinematics import check_kinematics

__all__ = ["execute", "render", "scene"]

LAWS = ("rigid", "wu")
#: Check grid: `r = 0` and a geometric grid to `r = 1e6` (all sliding beyond ~10).
_R_CHECK = np.concatenate([[0.0], np.geomspace(1e-4, 1e6, 500)])
#: What :func:`scene` reports to `progress`, in order: the reference, then each candidate.
STEPS = ("reference", "fit", "surrogate", "wall model", "exact", "quadrature")


def _throughput(fn, n, repeats):
    import jax
    import jax.numpy as jnp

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
    progress=None,
) -> dict:
    """Every candidate `phi'` model for one wall, with its error and speed; the cheapest
    that meets `rtol` chosen.

    Parameters
    ----------
    law : {"rigid", "wu"}
        Collision law (Eq. 15–19 or Eq. 21–26).
    kinematics : {"planar", "full"}
        With or without the planar step of Eq. 40.
    mu, e_w : float
        The wall's friction `>= 0` and restitution in `[0, 1]`.
    rtol : float
        Largest acceptable relative error of `phi'` over `r` in `[0, inf)`, in `(0, 1)`
        (absolute where `phi' = 0`: the frictionless wall, `k = 0`).
    n_points, repeats : int
        Throughput measured on `n_points` random `r` in `[0, 10]`, median of
        `repeats` (float64, after compilation).
    progress : callable, optional
        `progress(name)` as each of the :data:`STEPS` steps (the reference, then each
        candidate) is done.

    Returns
    -------
    dict
        `{"chosen": name or None, "reference": name, "law", "kinematics", "mu", "e_w", "k",
        "rtol", "error", "floor", "below_floor", "candidates": [{"method", "max_rel_error",
        "values_per_s", "meets", "reason", "note", "certified_max_rel_error"}, ...]}`; a
        candidate that does not apply has `max_rel_error` and `values_per_s` `None` and a
        `reason`. Every `max_rel_error` is the deviation measured here plus `floor`, the
        reference's own error bound (0 for `k = 0`, where the reference is the exact zero);
        `below_floor` is `rtol < floor`.
        The wall model's is the larger of that and its certificate (what `export` reports).

    Raises
    ------
    ValueError
        For an unknown law or kinematics, `mu`, `e_w` or `rtol` out of range, or `k`
        overflowing.
    """
    import jax.numpy as jnp

    import jaxbc
    from jaxbc._src.methods.wall_model import reference_error
    from jaxbc.apps.arguments import WALL_MODEL_K_MAX, law_of, number
    from jaxbc.methods import Exact, Fit, Quadrature, Surrogate

    if law not in LAWS:
        raise ValueError(f"unknown law {law!r}; choose one of: {', '.join(LAWS)}.")
    check_kinematics(kinematics)
    if not (isinstance(rtol, (int, float)) and 0 < rtol < 1):
        raise ValueError(f"rtol must be a number in (0, 1); got {rtol!r}.")
    wall = law_of(law, mu, e_w)  # checks mu and e_w
    k = float(wall.k)
    if not math.isfinite(k):
        raise ValueError(f"k = 3.5 mu (1 + e_w) overflows for mu = {number(mu)}.")
    done = progress or (lambda name: None)
    r = jnp.asarray(_R_CHECK)
    exact_here = law == "rigid" and kinematics == "planar"
    reference_method = Exact() if exact_here else Quadrature(nodes=32)
    reference = np.asarray(
        jaxbc.effective_specularity(r, law=wall, kinematics=kinematics, method=reference_method)
    )
    ref_name = "exact" if exact_here else "quadrature (32 nodes)"
    if not np.all(np.isfinite(reference)):
        raise RuntimeError(f"the reference {ref_name} is not finite for this wall (k = {k:g})")
    done("reference")
    zero = reference == 0  # only where phi' vanishes: the frictionless wall, k = 0
    # the reference's own error, measured against mpmath: no method is known more closely
    kind = "exact" if exact_here else "known"
    floor = 0.0 if k == 0 else reference_error(kind, kinematics, float)

    def error(approx):
        """Bound on the max relative error against the true `phi'`: the deviation from the
        reference plus its own bound; where `phi'` is exactly 0 the absolute value."""
        rel = np.abs(approx / np.where(zero, 1.0, reference) - 1.0)
        err = np.where(zero, np.abs(approx), rel)
        return float(np.max(err)) + floor if np.all(np.isfinite(approx)) else math.inf

    def measure(name, fn, certified=None, note=None):
        err = error(np.asarray(fn(r)))
        if certified is not None:  # the wall model's own, denser check grid: the larger counts
            err = max(err, certified)
        speed = _throughput(fn, n_points, repeats)
        done(name)
        return {
            "method": name,
            "max_rel_error": err,
            "values_per_s": speed,
            "meets": bool(err <= rtol),
            "reason": None,
            "note": note,
            "certified_max_rel_error": certified,
        }

    def skip(name, reason):
        done(name)
        return {
            "method": name,
            "max_rel_error": None,
            "values_per_s": None,
            "meets": False,
            "reason": reason,
            "note": None,
            "certified_max_rel_error": None,
        }

    candidates = []
    for name, m in (("fit (Eq. 43 + Eq. 44)", Fit()), ("surrogate", Surrogate())):
        lo, hi = m.k_range(law)
        if not m.supports(law, kinematics):
            candidates.append(skip(name, f"only for laws {list(m.laws)} with the planar step"))
        elif not lo <= k <= hi:
            shown = number(k, avoid=(lo, hi))
            candidates.append(skip(name, f"k = {shown} is outside its range [{lo:g}, {hi:g}]"))
        else:
            candidates.append(
                measure(name, lambda x, m=m: jaxbc.effective_specularity(x, law=wall, method=m))
            )
    try:
        if k > WALL_MODEL_K_MAX:
            raise ValueError(
                f"k = {number(k, avoid=(WALL_MODEL_K_MAX,))} is outside [0, "
                f"{WALL_MODEL_K_MAX:g}], the walls a wall model is built for"
            )
        model = jaxbc.wall_model(wall, kinematics=kinematics, rtol=rtol)
    except ValueError as e:  # the library's refusal of this rtol, stated as the reason
        reason = str(e)
        if "nan" in reason:
            reason = f"it cannot be built for k = {number(k)} (its build gives NaN)"
        candidates.append(skip(f"wall model (rtol={rtol:g})", reason))
    else:
        name = f"wall model ({model.pieces} + 1 pieces x {model.terms} terms)"
        certified = float(model.max_rel_error)
        note = f"certified {certified:.3g} on its own check grid, as export reports"
        candidates.append(measure(name, model, certified=certified, note=note))
    if exact_here:
        candidates.append(
            measure(
                "exact",
                lambda x: jaxbc.effective_specularity(x, law=wall, method=Exact()),
                note=f"the reference itself, within {floor:.2g} of the true phi'",
            )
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
        "error": "absolute (phi' = 0 for k = 0)" if k == 0 else "relative",
        "floor": floor,
        "below_floor": bool(rtol < floor),
        "candidates": candidates,
    }


def render(out: dict) -> str:
    """The text `python -m jaxbc scene` prints for :func:`scene`'s result `out`."""
    lines = [
        f"wall: law {out['law']}, {out['kinematics']} kinematics, mu = {out['mu']:g}, "
        f"e_w = {out['e_w']:g} (k = {out['k']:.6g}); rtol = {out['rtol']:g}; errors against "
        f"the true phi' over r in [0, inf) (the deviation from {out['reference']} plus its own "
        f"error bound {out['floor']:.2g})"
    ]
    if out["k"] == 0:
        lines.append("a frictionless wall: phi' = 0 for every r; the errors are absolute")
    label = "max abs. error" if out["k"] == 0 else "max rel. error"
    lines.append(f"{'':2}{'method':<40} {label:>14} {'values/s':>10}  meets")
    for c in out["candidates"]:
        mark = "*" if c["method"] == out["chosen"] else " "
        if c["reason"]:
            lines.append(f"{mark} {c['method']:<40} {'-':>14} {'-':>10}  no ({c['reason']})")
        else:
            note = f" ({c['note']})" if c["note"] else ""
            lines.append(
                f"{mark} {c['method']:<40} {c['max_rel_error']:14.2e} "
                f"{c['values_per_s']:10.3g}  {'yes' if c['meets'] else 'no'}{note}"
            )
    if out["below_floor"]:
        lines.append(
            f"rtol = {out['rtol']:g} is below the measured floor {out['floor']:.2g}: the "
            f"reference ({out['reference']}) is itself only known to within {out['floor']:.2g} "
            "of the true phi' (measured against mpmath), so no method can promise a smaller error"
        )
    lines.append(f"chosen (*): {out['chosen'] or 'none meets rtol'}")
    return "\n".join(lines)


def execute(args) -> int:
    """Run `python -m jaxbc scene` with parsed, checked `args`; returns the exit status."""
    from jaxbc.apps.arguments import progress_bar

    with progress_bar(args.quiet, total=len(STEPS), desc=f"scene: {STEPS[0]}", unit="step") as bar:

        def done(name):  # the bar names the step under way
            bar.update()
            bar.set_description_str(f"scene: {STEPS[min(bar.n, len(STEPS) - 1)]}")

        out = scene(
            args.law,
            kinematics=args.kinematics,
            mu=args.mu,
            e_w=args.e_w,
            rtol=args.rtol,
            progress=done,
        )
    print(json.dumps(out, allow_nan=False) if args.json else render(out))
    return 0
