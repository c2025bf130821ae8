"""``python -m jaxbc``: phi, refit, table, bench, scene, export, figures.

An application, not the library: it enables JAX float64 for its own process. Every argument is
checked before any work starts; bad arguments (and an output path that cannot be written) print
one line on stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

__all__ = ["check_writable", "main"]

LAWS = ("rigid", "wu")
NOTEBOOKS_EXTRA = "pip install 'jaxbc[notebooks]'"


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one clear line, status 2
        raise _UsageError(f"{self.prog}: error: {message}")


class _UsageError(Exception):
    pass


def _progress(quiet):
    t0 = time.perf_counter()

    def say(msg):
        if not quiet:
            print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)

    return say


def _finite(text):
    """argparse type: a finite float."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def _choices(seq):
    return ", ".join(seq)


def check_writable(option: str, path) -> None:
    """Raise ``ValueError`` unless ``path`` can be created or overwritten as a file."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{option} {path}: is a directory, not a file.")
    parent = path.parent
    if not parent.is_dir():
        raise ValueError(f"{option} {path}: the directory {parent} does not exist.")
    if not os.access(parent, os.W_OK | os.X_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise ValueError(f"{option} {path}: not writable.")


def _check_directory(option: str, path) -> None:
    """Raise ``ValueError`` unless ``path`` is, or can be created as, a writable directory."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{option} {path}: exists and is not a directory.")
    existing = next(p for p in (path, *path.absolute().parents) if p.exists())
    if not existing.is_dir():
        raise ValueError(f"{option} {path}: {existing} is not a directory.")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ValueError(f"{option} {path}: {existing} is not writable.")


def _parser() -> _Parser:
    from jaxbc.apps import bench, scene, table
    from jaxbc.apps.figures import FIGURES
    from jaxbc.methods import METHOD_NAMES as METHODS

    p = _Parser(prog="python -m jaxbc", description="Johnson-Jackson wall conditions (jaxbc).")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")

    a = sub.add_parser(
        "phi",
        help="phi' and phi for given slip, theta, mu, e_w",
        description="The effective specularity phi'(r, k) and phi (Eq. 41, 45-46) at one state.",
    )
    a.add_argument("--slip", type=_finite, required=True, help="slip velocity u_sl (m/s)")
    a.add_argument(
        "--theta", type=_finite, required=True, help="granular temperature Theta >= 0 (m^2/s^2)"
    )
    a.add_argument("--mu", type=_finite, required=True, help="particle-wall friction, >= 0")
    a.add_argument(
        "--e-w", type=_finite, required=True, help="particle-wall restitution, in [0, 1]"
    )
    a.add_argument("--d-p", type=_finite, help="particle diameter (m); with --dudn: spin")
    a.add_argument("--dudn", type=_finite, help="du_sl/dn at the wall (1/s); with --d-p: spin")
    a.add_argument(
        "--law",
        default="rigid",
        choices=LAWS,
        metavar="LAW",
        help=f"collision law (choices: {_choices(LAWS)}; default: rigid)",
    )
    a.add_argument(
        "--method",
        default="auto",
        choices=METHODS,
        metavar="METHOD",
        help=f"method for phi' (choices: {_choices(METHODS)}; default: auto, the most "
        "accurate available for the law)",
    )
    a.add_argument(
        "--json", action="store_true", help="print one JSON object (r is null for r = +-inf)"
    )

    a = sub.add_parser(
        "refit",
        help="refit Eq. 44 and the surrogate; print the error table",
        description="Refit Eq. 44 (phi'_0(k)) and the surrogate phi'(r, k) to a collision law "
        "(planar kinematics; reference: exact for rigid, quadrature for wu).",
    )
    a.add_argument(
        "--law",
        default="rigid",
        choices=LAWS,
        metavar="LAW",
        help=f"collision law to fit (choices: {_choices(LAWS)}; default: rigid)",
    )
    a.add_argument("--no-surrogate", action="store_true", help="refit Eq. 44 only (~10 s)")
    a.add_argument("--write-json", type=Path, metavar="FILE", help="write the results as JSON")
    a.add_argument("--write-c", type=Path, metavar="FILE", help="write C99 functions")
    a.add_argument("--write-fortran", type=Path, metavar="FILE", help="write Fortran functions")
    a.add_argument(
        "--mu", type=_finite, help="friction >= 0; with --e-w: print MFiX's PHIP0 line for the law"
    )
    a.add_argument("--e-w", type=_finite, help="restitution in [0, 1]; goes with --mu")
    a.add_argument("--json", action="store_true", help="print the results as JSON")
    a.add_argument("--quiet", action="store_true", help="no progress lines on stderr")

    a = sub.add_parser(
        "table",
        help="phi' on a small (r, k) table by every method, with errors and speeds",
        description=table.__doc__.splitlines()[0] + " (the same as python -m jaxbc.table)",
    )
    table.add_arguments(a)

    a = sub.add_parser(
        "bench",
        help="speed against error of the ways to compute phi'",
        description=bench.__doc__.splitlines()[0],
    )
    bench.add_arguments(a)

    a = sub.add_parser(
        "scene",
        help="the cheapest phi' model meeting a tolerance for one wall, every candidate listed",
        description=scene.__doc__.splitlines()[0],
    )
    scene.add_arguments(a)

    a = sub.add_parser(
        "export",
        help="write one wall's model as Fortran (MFiX PHIP_JJ arguments) and C",
        description="Build the wall model of one wall (jaxbc.wall_model) and write it as a "
        "Fortran 90 module jaxbc_wall (jaxbc_phip(uslip, g_theta)) and a C function.",
    )
    scene.add_export_arguments(a)
    # issue 18: the OpenFOAM library (jaxbc._src.fitting.openfoam)
    a.add_argument(
        "--openfoam", type=Path, metavar="DIR", help="write the OpenFOAM v1912 library source"
    )

    names = list(FIGURES)
    a = sub.add_parser(
        "figures",
        help="write the paper's figures as PNG (needs matplotlib)",
        description=f"Write the paper's figures as PNG. Needs matplotlib: {NOTEBOOKS_EXTRA}.",
    )
    a.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory")
    a.add_argument(
        "--only",
        nargs="+",
        choices=names,
        metavar="NAME",
        help=f"figure names (choices: {_choices(names)}; default: all)",
    )
    a.add_argument("--json", action="store_true", help="print the files written as JSON")
    a.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    return p


def _number(x):
    """A float for JSON: ``None`` where it is not finite (JSON has no inf or NaN)."""
    x = float(x)
    return x if math.isfinite(x) else None


def _cmd_phi(args):
    import jaxbc

    # the law as an instance: it carries mu and e_w (and so k)
    law = (jaxbc.WuEtAl if args.law == "wu" else jaxbc.RigidBody)(args.mu, args.e_w)
    spin = dict(d_p=args.d_p, dudn=args.dudn)
    # one code path: r (contact slip with spin, Eq. 46) and phi' as the library computes phi
    r = jaxbc.normalised_slip(args.slip, args.theta, **spin)
    phi_p = float(jaxbc.effective_specularity(r, law=law, method=args.method))
    phi = float(jaxbc.specularity(args.slip, args.theta, law=law, method=args.method, **spin))
    r, k = float(r), float(law.k)
    out = {
        "r": _number(r),
        "k": k,
        "phi_prime": phi_p,
        "phi": _number(phi),
        "law": args.law,
        "method": args.method,
    }
    if args.json:
        print(json.dumps(out))
    else:
        print(f"r = {r:.6g}  k = {k:.6g}  law = {args.law}  method = {args.method}")
        print(f"phi' = {phi_p:.10g}")
        print(f"phi  = {phi:.10g}")
    return 0


def _check_refit(args):
    """Every refit argument, before the fit starts."""
    if (args.mu is None) != (args.e_w is None):
        missing = "--e-w" if args.e_w is None else "--mu"
        raise ValueError(f"--mu and --e-w go together (MFiX PHIP0 line): give {missing} too.")
    if args.mu is not None:
        if args.mu < 0:
            raise ValueError(f"--mu must be >= 0, got {args.mu:g}.")
        if not 0 <= args.e_w <= 1:
            raise ValueError(f"--e-w must be in [0, 1], got {args.e_w:g}.")
    for opt in ("write_json", "write_c", "write_fortran"):
        path = getattr(args, opt)
        if path is not None:
            check_writable("--" + opt.replace("_", "-"), path)


def _cmd_refit(args):
    _check_refit(args)
    from jaxbc import export
    from jaxbc.fit import refit_eq44

    say = _progress(args.quiet or args.json)
    reference = "exact" if args.law == "rigid" else "quadrature"
    method = "auto" if args.law == "rigid" else "quadrature"
    fitted_for = {"law": args.law, "kinematics": "planar", "reference": reference}
    say(f"refitting Eq. 44 to phi'(0,k) of the {args.law} law on 0.2 <= k <= 10 (optax L-BFGS)")
    eq = refit_eq44(law=args.law, method=method, progress=say)
    say(f"Eq. 44 refit done ({eq.seconds:.1f} s)")
    result = {
        "fitted_for": fitted_for,
        "eq44": {"paper": list(_paper()), "refit": list(eq.coefficients)},
    }
    result["eq44_errors"] = eq.errors
    sur = None
    if not args.no_surrogate:
        from jaxbc.surrogate import fit_surrogate_shipped, surrogate_errors, surrogate_record

        say(f"fitting the surrogate to phi'(r,k) of the {args.law} law, 0.01 <= k <= 10")
        res = fit_surrogate_shipped(args.law, method=method, progress=say)
        say("measuring the surrogate on a dense grid")
        errs = surrogate_errors(res["params"], law=args.law, method=method)
        sur = surrogate_record(res, errs)
        result["surrogate"] = sur
    if args.mu is not None:
        result["mfix"] = export.mfix_phip0(
            args.mu, args.e_w, law=args.law, coefficients=eq.coefficients
        )
    e_ref = eq.errors["refit"]["phi0_max_rel"]
    if args.write_json:
        args.write_json.write_text(export.to_json(result))
    if args.write_c:
        txt = export.eq44_c(eq.coefficients, max_rel_error=e_ref, **fitted_for)
        if sur:
            txt += "\n" + export.surrogate_c(
                {"A": sur["A"], "C": sur["C"]},
                max_rel_error=sur["max_rel_error"]["k<=10"]["max_rel"],
                **fitted_for,
            )
        args.write_c.write_text("#include <math.h>\n\n" + txt)
    if args.write_fortran:
        txt = export.eq44_fortran(eq.coefficients, max_rel_error=e_ref, **fitted_for)
        if sur:
            txt += "\n" + export.surrogate_fortran(
                {"A": sur["A"], "C": sur["C"]},
                max_rel_error=sur["max_rel_error"]["k<=10"]["max_rel"],
                **fitted_for,
            )
        args.write_fortran.write_text(txt)
    if args.json:
        print(export.to_json(result), end="")
        return 0
    _print_table(eq, sur, result.get("mfix"), reference)
    return 0


def _paper():
    from jaxbc.correlations import EQ44_COEFFICIENTS

    return EQ44_COEFFICIENTS


def _print_table(eq, sur, mfix, reference):
    p, q = eq.errors["paper"], eq.errors["refit"]
    print(f"\nEq. 44 coefficients (phi'_0 = sum c_j k^j), law = {eq.law}")
    print(f"  {'j':>2}  {'paper (MFiX)':>24}  {'refit (jaxbc.fit)':>24}")
    for j, (a, b) in enumerate(zip(_paper(), eq.coefficients, strict=True)):
        print(f"  {j:>2}  {a:>24.16e}  {b:>24.16e}")
    head = f"Max errors vs {reference} (planar)"
    print(f"\n{head:<52}  {'paper':>9}  {'refit':>9}")
    rows = [
        ("phi'_0, relative, 0.2 <= k <= 10", "phi0_max_rel"),
        ("phi'_0, absolute, 0 < k <= 10 (polynomial)", "phi0_max_abs"),
        ("phi'_0 as MFiX (2k/7pi below 0.2), rel., 0<k<=10", "phi0_mfix_max_rel"),
        ("Eq. 43 fed by it, rel., r >= 0, 0.2 <= k <= 10", "eq43_max_rel"),
    ]
    for label, key in rows:
        print(f"  {label:<50}  {p[key]:9.3e}  {q[key]:9.3e}")
    print(
        f"  (Eq. 43's own error dominates: worst at r = {p['eq43_argmax_r']:.3g}, "
        f"k = {p['eq43_argmax_k']:.3g})"
    )
    if sur:
        print(
            "\nSurrogate (smooth; method='surrogate'), max relative error vs "
            f"{reference}, r in [0, inf):"
        )
        for key, v in sur["max_rel_error"].items():
            print(
                f"  0.01 <= {key:<8} {v['max_rel']:9.3e}   (worst at r = {v['r']:.3g}, "
                f"k = {v['k']:.3g})"
            )
        print(f"  fitted in {sur['fit_seconds']:.1f} s")
    if mfix:
        print("\nMFiX input:\n  " + mfix)


def _cmd_table(args):
    from jaxbc.apps import table

    return table.execute(args)


def _cmd_bench(args):
    from jaxbc.apps import bench

    return bench.execute(args)


def _cmd_figures(args):
    _check_directory("--out", args.out)
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise ValueError(
            f"figures need matplotlib, which is not installed: {NOTEBOOKS_EXTRA}"
        ) from None
    from jaxbc.apps import figures

    say = _progress(args.quiet or args.json)
    written = figures.write_all(args.out, only=args.only, progress=say)
    if args.json:
        print(json.dumps({"figures": [str(p) for p in written]}))
    else:
        for p in written:
            print(p)
    return 0


def _cmd_scene(args):
    from jaxbc.apps import scene

    return scene.execute(args)


def _cmd_export(args):
    from jaxbc.apps import scene

    if args.openfoam is not None:  # issue 18: the OpenFOAM library, and --c/--fortran if given
        from jaxbc._src.fitting.openfoam import execute_openfoam_export

        return execute_openfoam_export(args)
    return scene.execute_export(args)


COMMANDS = {
    "phi": _cmd_phi,
    "refit": _cmd_refit,
    "table": _cmd_table,
    "bench": _cmd_bench,
    "scene": _cmd_scene,
    "export": _cmd_export,
    "figures": _cmd_figures,
}


def main(argv=None) -> int:
    """Entry point of ``python -m jaxbc``; returns the exit status."""
    import jax

    jax.config.update("jax_enable_x64", True)  # the application's own process only
    parser = _parser()
    args = None
    try:
        try:
            args = parser.parse_args(argv)
        except SystemExit as e:  # --help
            return int(e.code or 0)
        if args.command is None:
            raise _UsageError(
                "python -m jaxbc: error: give a command: " + ", ".join(COMMANDS) + " (or --help)"
            )
        return COMMANDS[args.command](args)
    except _UsageError as e:
        print(str(e), file=sys.stderr)
        return 2
    except (ValueError, OSError) as e:
        where = f"python -m jaxbc {getattr(args, 'command', '')}".rstrip()
        message = " ".join(str(e).splitlines())  # one line
        print(f"{where}: error: {message}", file=sys.stderr)
        return 2
