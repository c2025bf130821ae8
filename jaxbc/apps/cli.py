"""`python -m jaxbc`: phi, refit, table, bench, scene, export, figures.

An application, not the library: it enables JAX float64 for its own process. Each command runs
in two phases. First its arguments are parsed and checked, before JAX is imported (this module
imports only the standard library): a bad argument, an output path that cannot be created,
two outputs on the same path, or a value whose derived quantities overflow print one line on
stderr, prefixed by the subcommand, and exit with status 2. Then the work runs; an exception
from the library there is a bug and shows as one (a traceback, status 1), never as a usage
error.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

__all__ = ["main", "main_of", "run"]

from jaxbc.apps.arguments import (
    FIGURE_NAMES,
    KINEMATICS,
    LAWS,
    METHOD_RULES,
    METHODS,
    NOTEBOOKS_EXTRA,
    OPENFOAM_FILES,
    PROG,
    WALL_MODEL_K_MAX,
    Parser,
    UsageError,
    Version,
    bench_arguments,
    build_wall_model,
    check_bench_outputs,
    check_output_directory,
    check_outputs,
    choices,
    interval,
    k_of,
    needs_matplotlib,
    number,
    progress_bar,
    quiet_argument,
    real,
    table_arguments,
    wall_arguments,
)


def _parser() -> Parser:
    p = Parser(
        prog=PROG,
        description="Johnson-Jackson wall conditions (jaxbc). Every command takes --json "
        "(results on stdout as JSON) and --quiet; an option that writes a file is named after "
        "its format (--c, --fortran, --json-file, --png, --openfoam).",
    )
    p.add_argument("--version", action=Version, help="print the version and exit")
    sub = p.add_subparsers(dest="command", parser_class=Parser, metavar="COMMAND")

    a = sub.add_parser(
        "phi",
        help="phi', phi and phi u_sl for given slip, theta, mu, e_w",
        description="The effective specularity phi'(r, k), phi and the product phi u_sl that "
        "enters the wall stress (Eq. 27, 41, 45-46) at one state; with --rtol also the wall "
        "model that export would write for this wall.",
    )
    a.add_argument("--slip", type=real(), required=True, help="slip velocity u_sl (m/s)")
    a.add_argument(
        "--theta", type=real(0), required=True, help="granular temperature Theta >= 0 (m^2/s^2)"
    )
    a.add_argument("--mu", type=real(0), required=True, help="particle-wall friction, >= 0")
    a.add_argument(
        "--e-w", type=real(0, 1), required=True, help="particle-wall restitution, in [0, 1]"
    )
    a.add_argument(
        "--d-p", type=real(0, lo_open=True), help="particle diameter > 0 (m); with --dudn: spin"
    )
    a.add_argument("--dudn", type=real(), help="du_sl/dn at the wall (1/s); with --d-p: spin")
    a.add_argument(
        "--law",
        default="rigid",
        choices=LAWS,
        metavar="LAW",
        help=f"collision law (choices: {choices(LAWS)}; default: rigid)",
    )
    a.add_argument(
        "--kinematics",
        default="planar",
        choices=KINEMATICS,
        metavar="KIN",
        help="with or without the planar step of Eq. 40 (choices: planar, full; default: planar)",
    )
    a.add_argument(
        "--method",
        default="auto",
        choices=METHODS,
        metavar="METHOD",
        help=f"method for phi' (choices: {choices(METHODS)}; default: auto, the most "
        "accurate available for the law and kinematics)",
    )
    a.add_argument(
        "--rtol",
        type=real(0, 1, lo_open=True, hi_open=True),
        help="also evaluate this wall's wall model built for this relative tolerance (what "
        "export writes), with its certified error",
    )
    a.add_argument("--json", action="store_true", help="print one JSON object (null for r = +-inf)")
    quiet_argument(a)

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
        help=f"collision law to fit (choices: {choices(LAWS)}; default: rigid)",
    )
    a.add_argument("--no-surrogate", action="store_true", help="refit Eq. 44 only (~10 s)")
    a.add_argument("--json-file", type=Path, metavar="FILE", help="write the results as JSON")
    a.add_argument("--c", type=Path, metavar="FILE", help="write C99 functions")
    a.add_argument("--fortran", type=Path, metavar="FILE", help="write Fortran functions")
    a.add_argument(
        "--mu", type=real(0), help="friction >= 0; with --e-w: print MFiX's PHIP0 line for the law"
    )
    a.add_argument("--e-w", type=real(0, 1), help="restitution in [0, 1]; goes with --mu")
    a.add_argument("--json", action="store_true", help="print the results as JSON")
    quiet_argument(a)

    a = sub.add_parser(
        "table",
        help="phi' on a small (r, k) table by every method, with errors and speeds",
        description="Print phi' on a small (r, k) table by every available method, with its "
        "error against a 40-digit evaluation of the integral definition and its speed (the "
        "same as python -m jaxbc.table).",
    )
    table_arguments(a)

    a = sub.add_parser(
        "bench",
        help="speed against error of the ways to compute phi'",
        description="Speed versus error of the ways to compute phi'(r, k) (Eq. 39-44): one row "
        "per method and node count, with peers (scipy, quadax) where installed. With the "
        "defaults it runs about 11 minutes on a 2-core CPU (a progress bar on a terminal); "
        "--quick well under one.",
    )
    bench_arguments(a)

    a = sub.add_parser(
        "scene",
        help="the cheapest phi' model meeting a tolerance for one wall, every candidate listed",
        description="Choose the cheapest way to compute phi'(r) that meets a tolerance for one "
        "wall: every candidate (Eq. 43, the surrogate, a wall model, exact, quadrature) with "
        "its max relative error over r in [0, inf) and its speed.",
    )
    wall_arguments(a, "relative tolerance on phi' over r in [0, inf), in (0, 1) (default: 1e-10)")
    a.add_argument("--json", action="store_true", help="print one JSON object")
    quiet_argument(a)

    a = sub.add_parser(
        "export",
        help="write one wall's model as Fortran (MFiX PHIP_JJ arguments), C or an OpenFOAM library",
        description="Build the wall model of one wall (jaxbc.wall_model) and write it as a "
        "Fortran module jaxbc_wall (jaxbc_phip(uslip, g_theta)), a C function, and/or the "
        "source of an OpenFOAM v1912 library of wall conditions (docs/export.md).",
    )
    wall_arguments(a, "relative tolerance of the wall model, in (0, 1) (default: 1e-10)")
    # each output: (option, what it writes); a new target adds its option here and in
    # _export_outputs
    a.add_argument(
        "--fortran", type=Path, metavar="FILE", help="write the Fortran 90 module jaxbc_wall"
    )
    a.add_argument("--c", type=Path, metavar="FILE", help="write the C function")
    a.add_argument(
        "--openfoam",
        type=Path,
        metavar="DIR",
        help="write an OpenFOAM v1912 library (jaxbcParticleSlip, jaxbcParticleTheta)",
    )
    a.add_argument("--json", action="store_true", help="print what was written as one JSON object")
    quiet_argument(a)

    a = sub.add_parser(
        "figures",
        help="write the paper's figures as PNG (needs matplotlib)",
        description=f"Write the paper's figures as PNG. Needs matplotlib: {NOTEBOOKS_EXTRA}.",
    )
    a.add_argument(
        "--png", type=Path, required=True, metavar="DIR", help="write the figures as DIR/NAME.png"
    )
    a.add_argument(
        "--only",
        nargs="+",
        choices=FIGURE_NAMES,
        metavar="NAME",
        help=f"figure names (choices: {choices(FIGURE_NAMES)}; default: all)",
    )
    a.add_argument("--json", action="store_true", help="print the files written as JSON")
    quiet_argument(a)
    return p


def _number(x):
    """A float for JSON: `None` where it is not finite (JSON has no inf or NaN)."""
    x = float(x)
    return x if math.isfinite(x) else None


# ---- phi


def _check_phi(args):
    args.k = k_of(args)
    if (args.d_p is None) != (args.dudn is None):
        missing = "--dudn" if args.dudn is None else "--d-p"
        raise UsageError(f"the spin correction needs --d-p and --dudn together: give {missing}.")
    args.u = args.slip
    if args.d_p is not None:
        args.u = args.slip - 0.25 * args.d_p * args.dudn  # Eq. 46
        if not math.isfinite(args.u):
            raise UsageError(
                f"--d-p {args.d_p:g} and --dudn {args.dudn:g} make the contact slip "
                "u = u_sl - (d_p/4) du_sl/dn overflow."
            )
    if not math.isfinite(3.0 * args.theta):
        raise UsageError(f"--theta {number(args.theta)} makes 3 Theta overflow.")
    _check_method(args)
    if args.rtol is not None:
        _check_wall_model_k(args, "--rtol asks for a wall model, but ")


def _method_used(method: str, law: str, kinematics: str) -> str:
    """The method `method` names for the law and kinematics (`"auto"`: `jaxbc.methods.
    auto_method`, the most accurate)."""
    if method != "auto":
        return method
    return "exact" if (law, kinematics) == ("rigid", "planar") else "quadrature"


def _check_method(args) -> None:
    """`--method` against `--law`, `--kinematics` and `k`, by the rules of `jaxbc.methods`
    (:data:`METHOD_RULES`), as `jaxbc.effective_specularity` would judge them."""
    name = _method_used(args.method, args.law, args.kinematics)
    rule = METHOD_RULES[name]
    if args.law not in rule["laws"] or args.kinematics not in rule["kinematics"]:
        able = [
            n
            for n, r in METHOD_RULES.items()
            if args.law in r["laws"] and args.kinematics in r["kinematics"]
        ]
        raise UsageError(
            f"--method {args.method}: method {name} does not support --law {args.law} with "
            f"--kinematics {args.kinematics} (it supports laws {choices(rule['laws'])} with "
            f"kinematics {choices(rule['kinematics'])}); available here: auto, {choices(able)}."
        )
    hi, hi_open = rule["k_max"].get(args.law, math.inf), rule["k_max_open"]
    if args.k > hi or (hi_open and args.k == hi):
        raise UsageError(
            f"--method {args.method}: k = 3.5 mu (1 + e_w) must lie in "
            f"{interval(0.0, hi, hi_open=hi_open)} for method {name} with law {args.law}; got "
            f"{number(args.k, avoid=(hi,))} (--mu {number(args.mu)}, --e-w {number(args.e_w)}). "
            f"Outside it use --method auto ({_method_used('auto', args.law, args.kinematics)} "
            "here)."
        )


def _check_wall_model_k(args, asked: str = "") -> None:
    """A wall model is built for `0 <= k <= WALL_MODEL_K_MAX` (`jaxbc.wall_model`): refuse a
    wall beyond, naming `--mu` and `--e-w` (not `--rtol`); `asked` says what asked for one."""
    if args.k > WALL_MODEL_K_MAX:
        raise UsageError(
            f"{asked}--mu {number(args.mu)} and --e-w {number(args.e_w)} give k = "
            f"{number(args.k, avoid=(WALL_MODEL_K_MAX,))} (3.5 mu (1 + e_w)), outside "
            f"{interval(0.0, WALL_MODEL_K_MAX)}, the walls a wall model is built for; for such "
            "a wall use python -m jaxbc phi (its exact or quadrature method)."
        )


def _run_phi(args):
    import jaxbc
    from jaxbc.methods import as_method

    law = (jaxbc.WuEtAl if args.law == "wu" else jaxbc.RigidBody)(args.mu, args.e_w)
    opts = dict(law=law, kinematics=args.kinematics)
    used = as_method(args.method, args.law, args.kinematics).name  # "auto": the one it picks
    spin = dict(d_p=args.d_p, dudn=args.dudn)
    # one code path: r (contact slip with spin, Eq. 46), phi' and phi u_sl as the library does
    r = jaxbc.normalised_slip(args.slip, args.theta, **spin)
    phi_p = float(jaxbc.effective_specularity(r, method=args.method, **opts))
    phi_u = float(
        jaxbc.specularity_times_slip(args.slip, args.theta, method=args.method, **opts, **spin)
    )
    spin_on = args.d_p is not None
    # phi = phi u_sl / u_sl; with spin it diverges at u_sl = 0, where only phi u_sl is defined
    phi = phi_u / args.slip if (spin_on and args.slip != 0) else (None if spin_on else phi_p)
    reverses = spin_on and args.u * args.slip < 0
    out = {
        "r": _number(r),
        "k": args.k,
        "phi_prime": phi_p,
        "phi": phi,
        "phi_u_slip": phi_u,
        "u_contact": args.u,
        "spin_reverses": bool(reverses),
        "law": args.law,
        "kinematics": args.kinematics,
        "method": args.method,
        "method_used": used,
    }
    if args.rtol is not None:
        model = build_wall_model(law, args.kinematics, args.rtol, f"{PROG} phi")
        out["wall_model"] = {
            "rtol": args.rtol,
            "pieces": model.pieces,
            "terms": model.terms,
            "certified_max_rel_error": float(model.max_rel_error),
            "phi_prime": float(jaxbc.effective_specularity(r, law=law, method=model)),
        }
    for key in ("phi_prime", "phi_u_slip"):  # the library promises finite values here
        if not math.isfinite(out[key]):
            raise RuntimeError(f"jaxbc returned {key} = {out[key]} for {vars(args)}")
    if args.json:
        print(json.dumps(out, allow_nan=False))
        return 0
    method = args.method if used == args.method else f"{args.method} ({used})"
    print(
        f"r = {float(r):.6g}  k = {args.k:.6g}  law = {args.law}  kinematics = {args.kinematics}  "
        f"method = {method}"
    )
    print(f"phi' = {phi_p:.10g}")
    where = f"; u = u_sl - (d_p/4) du_sl/dn = {args.u:.6g} m/s" if spin_on else ""
    print(f"phi u_sl = {phi_u:.10g} m/s  (the product in the wall stress, Eq. 27{where})")
    if phi is None:
        print("phi  = undefined: with spin phi diverges at u_sl = 0 (phi u_sl is finite)")
    else:
        print(f"phi  = {phi:.10g}")
    if reverses:
        print(
            "spin reverses the momentum transfer: the contact slip u and u_sl have opposite "
            "signs, so the wall pushes the particles along the slip (phi < 0)"
        )
    if args.rtol is not None:
        w = out["wall_model"]
        print(
            f"wall model (rtol {args.rtol:g}, {w['pieces']} + 1 pieces x {w['terms']} terms, "
            f"certified max rel. error {w['certified_max_rel_error']:.3g}): "
            f"phi' = {w['phi_prime']:.10g}"
        )
    return 0


# ---- refit


def _check_refit(args):
    if (args.mu is None) != (args.e_w is None):
        missing = "--e-w" if args.e_w is None else "--mu"
        raise UsageError(f"--mu and --e-w go together (MFiX PHIP0 line): give {missing} too.")
    if args.mu is not None:
        k_of(args)
    check_outputs([("--json-file", args.json_file), ("--c", args.c), ("--fortran", args.fortran)])


def _run_refit(args):
    from jaxbc import export
    from jaxbc.fit import refit_eq44

    reference = "exact" if args.law == "rigid" else "quadrature"
    method = "auto" if args.law == "rigid" else "quadrature"
    fitted_for = {"law": args.law, "kinematics": "planar", "reference": reference}
    with progress_bar(args.quiet, desc=f"refit Eq. 44 ({args.law})", unit="stage") as bar:

        def say(text):  # the fits' own progress lines: the bar's text, one step each
            bar.set_description_str(" ".join(text.split()))
            bar.update()

        eq = refit_eq44(law=args.law, method=method, progress=say)
        result = {
            "fitted_for": fitted_for,
            "eq44": {"paper": list(_paper()), "refit": list(eq.coefficients)},
        }
        result["eq44_errors"] = eq.errors
        sur = None
        if not args.no_surrogate:
            from jaxbc.surrogate import fit_surrogate_shipped, surrogate_errors, surrogate_record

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
    if args.json_file:
        args.json_file.write_text(export.to_json(result))
    if args.c:
        txt = export.eq44_c(eq.coefficients, max_rel_error=e_ref, **fitted_for)
        if sur:
            txt += "\n" + export.surrogate_c(
                {"A": sur["A"], "C": sur["C"]},
                max_rel_error=sur["max_rel_error"]["k<=10"]["max_rel"],
                **fitted_for,
            )
        args.c.write_text("#include <math.h>\n\n" + txt)
    if args.fortran:
        txt = export.eq44_fortran(eq.coefficients, max_rel_error=e_ref, **fitted_for)
        if sur:
            txt += "\n" + export.surrogate_fortran(
                {"A": sur["A"], "C": sur["C"]},
                max_rel_error=sur["max_rel_error"]["k<=10"]["max_rel"],
                **fitted_for,
            )
        args.fortran.write_text(txt)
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


# ---- table, bench, scene, export, figures


def _check_nothing(args):
    pass


def _run_table(args):
    from jaxbc.apps import table

    return table.execute(args)


def _run_bench(args):
    from jaxbc.apps import bench

    return bench.execute(args)


def _check_scene(args):
    args.k = k_of(args)  # a wall beyond WALL_MODEL_K_MAX: its wall model is listed as not built


def _run_scene(args):
    from jaxbc.apps import scene

    return scene.execute(args)


def _export_outputs(args):
    """`(option, path)` of every file `export` writes (`None`: not asked for), the files of
    `--openfoam DIR` (:data:`OPENFOAM_FILES`) included."""
    outputs = [("--fortran", args.fortran), ("--c", args.c)]
    if args.openfoam is not None:
        outputs += [("--openfoam", args.openfoam / rel) for rel in OPENFOAM_FILES]
    return outputs


def _check_export(args):
    args.k = k_of(args)
    _check_wall_model_k(args)
    outputs = _export_outputs(args)
    if args.openfoam is None and all(path is None for _, path in outputs):
        raise UsageError(
            "give " + ", ".join(f"{o} FILE" for o, _ in outputs) + " and/or --openfoam DIR."
        )
    dirs = [] if args.openfoam is None else [("--openfoam", args.openfoam)]
    check_outputs(outputs, dirs)


def _run_export(args):
    from jaxbc.apps import export

    return export.execute(args)


def _check_figures(args):
    needs_matplotlib("figures")  # before the directory is created
    check_output_directory("--png", args.png)


def _run_figures(args):
    from jaxbc.apps import figures

    names = args.only or FIGURE_NAMES
    written = []
    with progress_bar(args.quiet, total=len(names), desc="figures", unit="figure") as bar:
        for name in names:
            bar.set_description_str(f"drawing {name}")
            written += figures.write_all(args.png, only=[name])
            bar.update()
    if args.json:
        print(json.dumps({"figures": [str(p) for p in written]}))
    else:
        for p in written:
            print(p)
    return 0


#: command -> (argument checks, work): the checks raise only `UsageError`
COMMANDS = {
    "phi": (_check_phi, _run_phi),
    "refit": (_check_refit, _run_refit),
    "table": (_check_nothing, _run_table),
    "bench": (check_bench_outputs, _run_bench),
    "scene": (_check_scene, _run_scene),
    "export": (_check_export, _run_export),
    "figures": (_check_figures, _run_figures),
}


def _enable_x64():
    import jax

    jax.config.update("jax_enable_x64", True)  # the application's own process only


def main(argv=None) -> int:
    """Entry point of `python -m jaxbc`; returns the exit status.

    Arguments are parsed and checked before JAX is imported; a bad one prints one line on
    stderr and gives status 2. Exceptions of the work itself propagate (a bug is a traceback).

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: `sys.argv[1:]`).

    Returns
    -------
    int
        The exit status: 0, or 2 for a usage error (`--help` gives 0).

    Raises
    ------
    Exception
        Whatever the library raises during the work: a bug, shown as a traceback.
    """
    parser = _parser()
    prog = PROG
    try:
        try:
            args, extra = parser.parse_known_args(argv)
        except SystemExit as e:  # --help, --version
            return int(e.code or 0)
        if args.command is None:
            raise UsageError(
                "give a command: " + ", ".join(COMMANDS) + " (or --help)"
                if not extra
                else f"unrecognized arguments: {' '.join(extra)}",
                prog=PROG,
            )
        prog = f"{PROG} {args.command}"
        if extra:  # reported by the subcommand that does not know them
            raise UsageError(f"unrecognized arguments: {' '.join(extra)}", prog=prog)
    except UsageError as e:
        return _usage_error(e, prog)
    return run(args.command, args, prog)


def run(command: str, args, prog: str) -> int:
    """Check the parsed `args` of `command`, then do its work; returns the exit status.

    For a program that parses one command's arguments itself (`python -m jaxbc.table`).

    Parameters
    ----------
    command : str
        One of :data:`COMMANDS`.
    args : argparse.Namespace
        Its parsed arguments.
    prog : str
        The program's name, for an error line.

    Returns
    -------
    int
        0, or 2 after printing a usage error on one line.
    """
    check, work = COMMANDS[command]
    try:
        check(args)
        _enable_x64()
        # the work raises UsageError only where the CLI itself refuses what the arguments ask
        # for (export: a wall model the library declines to build for this rtol)
        return work(args)
    except UsageError as e:
        return _usage_error(e, prog)


def main_of(command: str, prog: str, description: str, argv=None) -> int:
    """`python -m jaxbc COMMAND` as a program of its own named `prog` (`python -m jaxbc.table`):
    the same options, checks and one-line errors.

    Parameters
    ----------
    command : str
        One of :data:`COMMANDS` whose options take no subcommand (`"table"`).
    prog, description : str
        The program's name and its `--help` description.
    argv : list of str, optional
        The arguments (default: `sys.argv[1:]`).

    Returns
    -------
    int
        The exit status, as for :func:`main`.
    """
    parser = Parser(prog=prog, description=description)
    parser.add_argument("--version", action=Version, help="print the version and exit")
    {"table": table_arguments}[command](parser)
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, --version
        return int(e.code or 0)
    except UsageError as e:
        return _usage_error(e, prog)
    return run(command, args, prog)


#: the argparse errors after which the options are the answer
_SEE_HELP = ("unrecognized arguments", "the following arguments are required")


def _usage_error(e: UsageError, prog: str) -> int:
    """Print `e` as one line on stderr; return 2."""
    prog = e.prog or prog
    message = " ".join(str(e).split())  # one line
    if message.startswith(_SEE_HELP):
        message += f" (see {prog} --help)"
    print(f"{prog}: error: {message}", file=sys.stderr)
    return 2
