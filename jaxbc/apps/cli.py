"""``python -m jaxbc``: phi, refit, bench, figures.

An application, not the library: it enables JAX float64 for its own process. Bad arguments
print one line and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

__all__ = ["main"]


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


def _parser() -> _Parser:
    p = _Parser(prog="python -m jaxbc", description="Johnson-Jackson wall conditions (jaxbc).")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)

    a = sub.add_parser("phi", help="phi' and phi for given slip, theta, mu, e_w")
    a.add_argument("--slip", type=float, required=True, help="slip velocity u_sl (m/s)")
    a.add_argument("--theta", type=float, required=True, help="granular temperature (m^2/s^2)")
    a.add_argument("--mu", type=float, required=True, help="particle-wall friction")
    a.add_argument("--e-w", type=float, required=True, help="particle-wall restitution")
    a.add_argument("--d-p", type=float, help="particle diameter (m), with --dudn: spin")
    a.add_argument("--dudn", type=float, help="du_sl/dn at the wall (1/s)")
    a.add_argument("--law", default="rigid", choices=["rigid", "wu"])
    a.add_argument("--method", default="auto")
    a.add_argument("--json", action="store_true", help="JSON output")

    a = sub.add_parser("refit", help="refit Eq. 44 and the surrogate; print the error table")
    a.add_argument("--law", default="rigid", choices=["rigid", "wu"])
    a.add_argument("--no-surrogate", action="store_true", help="Eq. 44 only")
    a.add_argument("--write-json", type=Path, metavar="FILE")
    a.add_argument("--write-c", type=Path, metavar="FILE")
    a.add_argument("--write-fortran", type=Path, metavar="FILE")
    a.add_argument("--mu", type=float, help="with --e-w: print MFiX's PHIP0 line")
    a.add_argument("--e-w", type=float)
    a.add_argument("--json", action="store_true")
    a.add_argument("--quiet", action="store_true", help="no progress lines")

    a = sub.add_parser("bench", help="speed vs error table (benchmarks/speed_vs_error.py)")
    a.add_argument("--quick", action="store_true")
    a.add_argument("--json", action="store_true")

    a = sub.add_parser("figures", help="write the paper's figures as PNG")
    a.add_argument("--out", type=Path, required=True)
    a.add_argument("--only", nargs="*", help="figure names (default: all)")
    a.add_argument("--json", action="store_true")
    a.add_argument("--quiet", action="store_true")
    return p


def _cmd_phi(args):
    from jaxbc._src.collision import WuEtAl
    from jaxbc._src.methods.specularity import effective_specularity, specularity

    # the law as an instance: by name, the quadrature method would not see which law is meant
    law = WuEtAl(args.mu, args.e_w) if args.law == "wu" else args.law
    kw = dict(mu=args.mu, e_w=args.e_w, law=law, method=args.method)
    if (args.d_p is None) != (args.dudn is None):
        raise ValueError("the spin correction needs both --d-p and --dudn (or neither).")
    phi = float(specularity(args.slip, args.theta, d_p=args.d_p, dudn=args.dudn, **kw))
    u = args.slip if args.d_p is None else args.slip - 0.25 * args.d_p * args.dudn
    r = u / (3.0 * args.theta) ** 0.5 if args.theta > 0 else float("inf")
    k = 3.5 * args.mu * (1.0 + args.e_w)
    phi_p = float(effective_specularity(r, k, law=law, method=args.method))
    out = {"r": r, "k": k, "phi_prime": phi_p, "phi": phi, "law": args.law, "method": args.method}
    if args.json:
        print(json.dumps(out))
    else:
        print(f"r = {r:.6g}  k = {k:.6g}  law = {args.law}  method = {args.method}")
        print(f"phi' = {phi_p:.10g}")
        print(f"phi  = {phi:.10g}")
    return 0


def _cmd_refit(args):
    from jaxbc._src.fitting import export
    from jaxbc._src.fitting.fit import refit_eq44

    say = _progress(args.quiet or args.json)
    method = "auto" if args.law == "rigid" else "quadrature"
    say(f"refitting Eq. 44 to phi'(0,k) of the {args.law} law on 0.2 <= k <= 10 (optax L-BFGS)")
    eq = refit_eq44(law=args.law, method=method, progress=say)
    say(f"Eq. 44 refit done ({eq.seconds:.1f} s)")
    result = {"eq44": {"paper": list(_paper()), "refit": list(eq.coefficients)}}
    result["eq44_errors"] = eq.errors
    sur = None
    if not args.no_surrogate:
        from jaxbc._src.methods.surrogate import (
            fit_surrogate_shipped,
            surrogate_errors,
            surrogate_record,
        )

        say(f"fitting the surrogate to phi'(r,k) of the {args.law} law, 0.01 <= k <= 10")
        res = fit_surrogate_shipped(args.law, method=method, progress=say)
        say("measuring the surrogate on a dense grid")
        errs = surrogate_errors(res["params"], law=args.law, method=method)
        sur = surrogate_record(res, errs)
        result["surrogate"] = sur
    if args.mu is not None or args.e_w is not None:
        if args.mu is None or args.e_w is None:
            raise ValueError("--mu and --e-w go together (MFiX PHIP0 line).")
        result["mfix"] = export.mfix_phip0(args.mu, args.e_w)
    e_ref = eq.errors["refit"]["phi0_max_rel"]
    if args.write_json:
        args.write_json.write_text(export.to_json(result))
    if args.write_c:
        txt = export.eq44_c(eq.coefficients, max_rel_error=e_ref)
        if sur:
            txt += "\n" + export.surrogate_c(
                {"A": sur["A"], "C": sur["C"]},
                max_rel_error=sur["max_rel_error"]["k<=10"]["max_rel"],
            )
        args.write_c.write_text("#include <math.h>\n\n" + txt)
    if args.write_fortran:
        txt = export.eq44_fortran(eq.coefficients, max_rel_error=e_ref)
        if sur:
            txt += "\n" + export.surrogate_fortran(
                {"A": sur["A"], "C": sur["C"]},
                max_rel_error=sur["max_rel_error"]["k<=10"]["max_rel"],
            )
        args.write_fortran.write_text(txt)
    if args.json:
        print(export.to_json(result), end="")
        return 0
    _print_table(eq, sur, result.get("mfix"))
    return 0


def _paper():
    from jaxbc._src.methods.correlations import EQ44_COEFFICIENTS

    return EQ44_COEFFICIENTS


def _print_table(eq, sur, mfix):
    p, q = eq.errors["paper"], eq.errors["refit"]
    print(f"\nEq. 44 coefficients (phi'_0 = sum c_j k^j), law = {eq.law}")
    print(f"  {'j':>2}  {'paper (MFiX)':>24}  {'refit (jaxbc.fit)':>24}")
    for j, (a, b) in enumerate(zip(_paper(), eq.coefficients, strict=True)):
        print(f"  {j:>2}  {a:>24.16e}  {b:>24.16e}")
    print("\nMax errors against the reference                      paper      refit")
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
            "\nSurrogate (smooth; method='surrogate'), max relative error vs exact, r in [0, inf):"
        )
        for key, v in sur["max_rel_error"].items():
            print(
                f"  0.01 <= {key:<8} {v['max_rel']:9.3e}   (worst at r = {v['r']:.3g}, "
                f"k = {v['k']:.3g})"
            )
        print(f"  fitted in {sur['fit_seconds']:.1f} s")
    if mfix:
        print("\nMFiX input:\n  " + mfix)


def _cmd_bench(args):
    root = Path(__file__).resolve().parents[1]
    path = root / "benchmarks" / "speed_vs_error.py"
    if not path.exists():
        print(
            "jaxbc bench: benchmarks/speed_vs_error.py is not available in this checkout "
            "(it comes with the quadrature work).",
            file=sys.stderr,
        )
        return 1
    import importlib.util

    spec = importlib.util.spec_from_file_location("speed_vs_error", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    argv = (["--quick"] if args.quick else []) + (["--json"] if args.json else [])
    return int(mod.main(argv) or 0)


def _cmd_figures(args):
    try:
        from jaxbc.apps import figures
    except ImportError:
        print(
            "python -m jaxbc figures: jaxbc.figures is not available yet in this checkout.",
            file=sys.stderr,
        )
        return 1

    say = _progress(args.quiet or args.json)
    written = figures.write_all(args.out, only=args.only, progress=say)
    if args.json:
        print(json.dumps({"figures": [str(p) for p in written]}))
    else:
        for p in written:
            print(p)
    return 0


def main(argv=None) -> int:
    """Entry point of ``python -m jaxbc``; returns the exit status."""
    import jax

    jax.config.update("jax_enable_x64", True)  # the application's own process only
    parser = _parser()
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            raise _UsageError("python -m jaxbc: error: give a command: phi, refit, bench, figures")
        cmd = {"phi": _cmd_phi, "refit": _cmd_refit, "bench": _cmd_bench, "figures": _cmd_figures}[
            args.command
        ]
        return cmd(args)
    except _UsageError as e:
        print(str(e), file=sys.stderr)
        return 2
    except ValueError as e:
        print(f"python -m jaxbc {getattr(args, 'command', '')}: error: {e}", file=sys.stderr)
        return 2
