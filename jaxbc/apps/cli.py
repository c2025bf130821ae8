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

import argparse
import json
import math
import os
import re
import sys
import tempfile
from importlib.util import find_spec
from pathlib import Path

__all__ = [
    "UsageError",
    "build_wall_model",
    "check_output_directory",
    "check_outputs",
    "check_writable",
    "main",
    "main_of",
    "number",
    "progress_bar",
    "run",
]

PROG = "python -m jaxbc"
LAWS = ("rigid", "wu")
KINEMATICS = ("planar", "full")
#: `jaxbc.methods.METHOD_NAMES`, written out so that parsing needs no JAX (a test keeps them equal)
METHODS = ("auto", "exact", "series", "fit", "quadrature", "surrogate")
#: What `jaxbc.methods` states of each named method, written out for the same reason (a test
#: compares them with the library's method objects): the law kinds and kinematics it supports
#: and, per law, the upper end of its range of `k` (the lower end is 0) and whether it is open.
#: `"auto"` is `exact` for the rigid body with the planar step, `quadrature` otherwise.
METHOD_RULES = {
    "exact": {"laws": ("rigid",), "kinematics": ("planar",), "k_max": {}, "k_max_open": False},
    "series": {
        "laws": ("rigid",),
        "kinematics": ("planar",),
        "k_max": {"rigid": 1.0},
        "k_max_open": True,
    },
    "fit": {
        "laws": ("rigid",),
        "kinematics": ("planar",),
        "k_max": {"rigid": 10.0},
        "k_max_open": False,
    },
    "quadrature": {
        "laws": ("rigid", "wu"),
        "kinematics": KINEMATICS,
        "k_max": {},
        "k_max_open": False,
    },
    "surrogate": {
        "laws": ("rigid", "wu"),
        "kinematics": ("planar",),
        "k_max": {"wu": 10.0},
        "k_max_open": False,
    },
}
#: `jaxbc._src.methods.wall_model.K_MAX`: a wall model is built for `0 <= k <= 1e4` (kept
#: equal by a test)
WALL_MODEL_K_MAX = 1e4
#: `jaxbc.apps.figures.FIGURES`' names, written out for the same reason (kept equal by a test)
FIGURE_NAMES = (
    "fig2",
    "fig3",
    "fig4",
    "fig5",
    "fig6",
    "fig7",
    "fig8",
    "figA1",
    "kinematics",
    "fig9",
)
#: the files of `export --openfoam DIR` relative to `DIR`, every one checked first: the first
#: column of the library's own list (read as a file, so that parsing needs no JAX)
OPENFOAM_FILES = tuple(
    line.split()[0]
    for line in (Path(__file__).parents[1] / "data" / "openfoam" / "files.txt")
    .read_text(encoding="utf-8")
    .splitlines()
    if line.strip() and not line.startswith("#")
)
NOTEBOOKS_EXTRA = "pip install 'jaxbc[notebooks]'"


class UsageError(Exception):
    """A bad command-line argument: printed as one line, exit status 2.

    Raised only by the argument checks, never for an exception of the library.
    """

    def __init__(self, message: str, prog: str | None = None):
        super().__init__(message)
        self.prog = prog


#: argparse takes `-5e1` or `-inf` for an option (its own pattern knows only `-5` and `-.5`):
#: every spelling of a negative float is a value, which the range checks then judge
_NEGATIVE_NUMBER = re.compile(
    r"^-(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE
)


class _Version(argparse.Action):
    """`--version`: `jaxbc.__version__` (importing `jaxbc` imports no JAX)."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        import jaxbc

        print(f"{parser.prog} {jaxbc.__version__}")
        parser.exit()


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):  # one line, status 2, named after the (sub)command
        raise UsageError(message, prog=self.prog)


def progress_bar(quiet: bool, total: int | None = None, desc: str = "", unit: str = "step"):
    """A progress bar on stderr (`tqdm`) for a command that runs longer than a few seconds.

    Off with `--quiet` and, by tqdm's own rule (`disable=None`), where stderr is not a
    terminal: a log, a pipe or a test sees no bar; stdout (the results, `--json`) never does.
    It disappears when closed (`leave=False`). Imported in the work phase only.

    Parameters
    ----------
    quiet : bool
        `--quiet`: no bar at all.
    total : int, optional
        The number of steps, where known (otherwise a count and the elapsed time).
    desc : str
        The text before the bar; `bar.set_description_str(text)` replaces it as the work goes.
    unit : str
        What a step is.

    Returns
    -------
    tqdm.tqdm
        Use as a context manager; `bar.write(text, file=...)` prints a line above it.

    Raises
    ------
    ImportError
        If tqdm (a dependency of jaxbc) is not installed.
    """
    from tqdm import tqdm

    return tqdm(
        total=total,
        desc=desc,
        unit=unit,
        file=sys.stderr,
        disable=True if quiet else None,
        leave=False,
        dynamic_ncols=True,
        # no total, no bar: the text, the steps done and the time so far
        bar_format=None if total is not None else "{desc} ({n_fmt} {unit}s, {elapsed})",
    )


def number(x: float, avoid=()) -> str:
    """`x` for a message: as typed where it has at most 10 significant digits (`0.3`, `1e-17`),
    else to 6 (`k = 1.995`, not `1.9949999999999999`); more where 6 would print one of `avoid`
    (a range's end) that `x` is not, so that a value just outside a range never reads as its end.

    JSON keeps every number at full precision; only text rounds.

    Parameters
    ----------
    x : float
        The number.
    avoid : iterable of float
        Values the text must not read as unless `x` is one of them.

    Returns
    -------
    str
        The text (`inf`, `nan` as Python writes them).

    Raises
    ------
    TypeError, ValueError
        If `x` is not a number.
    """
    x = float(x)
    if not math.isfinite(x):
        return str(x)
    short = f"{x:.10g}"
    if float(short) == x:
        return short
    for digits in range(6, 18):
        text = f"{x:.{digits}g}"
        if not any(float(text) == a != x for a in avoid):
            return text
    return repr(x)  # pragma: no cover - 17 digits tell every float apart


def _interval(lo, hi, lo_open=False, hi_open=False) -> str:
    right = ")" if (hi_open or hi == math.inf) else "]"
    return f"{'(' if lo_open else '['}{lo:g}, {'inf' if hi == math.inf else f'{hi:g}'}{right}"


def _real(lo=-math.inf, hi=math.inf, *, lo_open=False, hi_open=False):
    """argparse type: a finite float in an interval (the message states the interval)."""
    bounded = lo > -math.inf or hi < math.inf
    where = _interval(lo, hi, lo_open, hi_open)
    finite = f"a finite number in {where}" if bounded else "a finite number"

    def convert(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be {finite}; got {text!r}")
        if value < lo or value > hi or (lo_open and value == lo) or (hi_open and value == hi):
            raise argparse.ArgumentTypeError(f"must lie in {where}; got {text}")
        return value

    return convert


def _count(text):
    """argparse type: a whole number >= 1, also written as a float (`1e6`, the help's style)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value == int(value)):
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1; got {text!r}")
    if value < 1 or value > 1e9:
        raise argparse.ArgumentTypeError(f"must lie in [1, 1e9]; got {text}")
    return int(value)


def _choices(seq):
    return ", ".join(seq)


def check_writable(option: str, path) -> None:
    """Raise `UsageError` unless `path` can be opened for writing as a file.

    The check creates the file (and removes it again when it did not exist): permission bits
    say nothing to root, and a path such as `/proc/x` only fails when it is opened.

    Parameters
    ----------
    option : str
        The option that names the path (for the message), e.g. `"--c"`.
    path : path-like
        The file to be written.

    Raises
    ------
    UsageError
        If `path` is a directory, its directory does not exist, or it cannot be opened for
        writing.
    """
    path = Path(path)
    if path.is_dir():
        raise UsageError(f"{option} {path}: is a directory, not a file.")
    if not path.parent.is_dir():
        raise UsageError(f"{option} {path}: the directory {path.parent} does not exist.")
    existed = path.exists()
    try:
        with open(path, "a"):  # appends nothing: an existing file keeps its contents
            pass
    except OSError as e:
        raise UsageError(f"{option} {path}: cannot be written ({e.strerror}).") from None
    if not existed:
        path.unlink(missing_ok=True)


def check_outputs(outputs, directories=()) -> None:
    """Check every path a command writes, before it writes any: each file writable, no path
    twice, no file where another output needs a directory.

    All of it is inspected first (nothing is created while a check can still fail); then the
    `directories` are created and probed (:func:`check_output_directory`) and each file
    whose directory exists is probed (:func:`check_writable`).

    Parameters
    ----------
    outputs : iterable of (str, path-like or None)
        Every file of one command, as `(option, path)`; the files a directory option writes
        (`--openfoam DIR`: `DIR/Make/files`, ...) are listed under that option.
    directories : iterable of (str, path-like)
        The directories the command creates (with parents) and writes in, as `(option,
        path)`; a file inside one may lie in a subdirectory that does not exist yet.

    Raises
    ------
    UsageError
        If two options name the same file (after resolving links and `..`), a file is needed
        as a directory by another output (or is itself an output directory), an existing file
        stands where a directory must be created, an existing directory where a file is to be
        written, a file's directory does not exist (and no output directory creates it), or a
        path cannot be written.
    """
    files = [(option, Path(path)) for option, path in outputs if path is not None]
    dirs = [(option, Path(path)) for option, path in directories]
    _check_paths(files, dirs)
    for option, path in dirs:
        check_output_directory(option, path)
    for option, path in files:
        if path.parent.is_dir():
            check_writable(option, path)


def _check_paths(files, dirs) -> None:
    """The inspections of :func:`check_outputs` (nothing is created)."""
    key = os.path.realpath
    seen = {}
    for option, path in files:
        if key(path) in seen:
            raise UsageError(
                f"{seen[key(path)]} and {option} name the same file {path}: the second would "
                "overwrite the first; give two paths."
            )
        seen[key(path)] = option
    roots = [(option, Path(key(d))) for option, d in dirs]
    needed = {}  # realpath of a directory an output needs -> (option, the output)
    for option, path in [*files, *dirs]:
        for parent in Path(key(path)).parents:
            needed.setdefault(str(parent), (option, path))
    for option, d in roots:
        needed.setdefault(str(d), (option, d))
    for option, path in files:
        if key(path) in needed:
            other, out = needed[key(path)]
            raise UsageError(
                f"{option} {path}: {other} needs it as a directory (for {out}); give another path."
            )
    for option, d in dirs:
        if d.exists() and not d.is_dir():
            raise UsageError(f"{option} {d}: exists and is not a directory.")
    for option, path in files:
        if path.is_dir():
            raise UsageError(f"{option} {path}: is a directory, not a file.")
        real = Path(key(path))
        root = next((r for _, r in roots if r in real.parents), None)
        if root is None:
            if not real.parent.is_dir():
                raise UsageError(f"{option} {path}: the directory {path.parent} does not exist.")
            continue
        for i, parent in enumerate(real.parents):  # the directories below the output one, it
            if parent != root and root not in parent.parents:
                break
            if parent.exists() and not parent.is_dir():
                shown = path.parents[i] if i < len(path.parents) else parent  # as given
                raise UsageError(
                    f"{option} {path}: {shown} exists and is not a directory; move it, or "
                    "give another directory."
                )


def check_output_directory(option: str, path) -> None:
    """Raise `UsageError` unless `path` is, or can be created as, a directory to write in.

    The directory is created, and a file created and removed in it.

    Parameters
    ----------
    option : str
        The option that names the directory (for the message).
    path : path-like
        The directory.

    Raises
    ------
    UsageError
        If `path` exists and is not a directory, or cannot be created or written in.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UsageError(f"{option} {path}: exists and is not a directory.")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as e:
        raise UsageError(f"{option} {path}: cannot be written ({e.strerror}).") from None


def _k_of(args) -> float:
    """`k = (7/2) mu (1 + e_w)` (Eq. 39), refused when it overflows."""
    k = 3.5 * args.mu * (1.0 + args.e_w)
    if not math.isfinite(k):
        raise UsageError(
            f"--mu {number(args.mu)} makes k = 3.5 mu (1 + e_w) overflow (the largest float is "
            f"{sys.float_info.max:.3g})."
        )
    return k


def _wall_arguments(parser, rtol_help, rtol_default=1e-10):
    """The wall of `scene`, `export` (and `phi`): law, kinematics, mu, e_w, rtol."""
    parser.add_argument(
        "--law",
        default="rigid",
        choices=LAWS,
        metavar="LAW",
        help=f"collision law (choices: {_choices(LAWS)}; default: rigid)",
    )
    parser.add_argument(
        "--kinematics",
        default="planar",
        choices=KINEMATICS,
        metavar="KIN",
        help="with or without the planar step of Eq. 40 (choices: planar, full; default: planar)",
    )
    parser.add_argument("--mu", type=_real(0), required=True, help="particle-wall friction, >= 0")
    parser.add_argument(
        "--e-w", type=_real(0, 1), required=True, help="particle-wall restitution, in [0, 1]"
    )
    parser.add_argument(
        "--rtol",
        type=_real(0, 1, lo_open=True, hi_open=True),
        default=rtol_default,
        help=rtol_help,
    )


def _quiet_argument(p):
    """`--quiet`, the same for every command."""
    p.add_argument(
        "--quiet", action="store_true", help="no progress bar or notes on stderr, errors only"
    )


def _bench_arguments(p):
    p.add_argument(
        "--quick",
        action="store_true",
        help="small sizes, default nodes only, no quadax row (well under a minute)",
    )
    p.add_argument(
        "--points", type=_count, help="points for the throughputs (default 1e6; 5e3 with --quick)"
    )
    p.add_argument("--repeats", type=_count, help="timed runs per row (default 5; 3 with --quick)")
    p.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object (rows, summary, notes) on stdout; the table goes to stderr",
    )
    p.add_argument("--json-file", type=Path, metavar="FILE", help="also write the JSON to FILE")
    p.add_argument(
        "--png", type=Path, metavar="FILE", help="plot speed against error (needs matplotlib)"
    )
    _quiet_argument(p)
    return p


def _parser() -> _Parser:
    p = _Parser(
        prog=PROG,
        description="Johnson-Jackson wall conditions (jaxbc). Every command takes --json "
        "(results on stdout as JSON) and --quiet; an option that writes a file is named after "
        "its format (--c, --fortran, --json-file, --png, --openfoam).",
    )
    p.add_argument("--version", action=_Version, help="print the version and exit")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")

    a = sub.add_parser(
        "phi",
        help="phi', phi and phi u_sl for given slip, theta, mu, e_w",
        description="The effective specularity phi'(r, k), phi and the product phi u_sl that "
        "enters the wall stress (Eq. 27, 41, 45-46) at one state; with --rtol also the wall "
        "model that export would write for this wall.",
    )
    a.add_argument("--slip", type=_real(), required=True, help="slip velocity u_sl (m/s)")
    a.add_argument(
        "--theta", type=_real(0), required=True, help="granular temperature Theta >= 0 (m^2/s^2)"
    )
    a.add_argument("--mu", type=_real(0), required=True, help="particle-wall friction, >= 0")
    a.add_argument(
        "--e-w", type=_real(0, 1), required=True, help="particle-wall restitution, in [0, 1]"
    )
    a.add_argument(
        "--d-p", type=_real(0, lo_open=True), help="particle diameter > 0 (m); with --dudn: spin"
    )
    a.add_argument("--dudn", type=_real(), help="du_sl/dn at the wall (1/s); with --d-p: spin")
    a.add_argument(
        "--law",
        default="rigid",
        choices=LAWS,
        metavar="LAW",
        help=f"collision law (choices: {_choices(LAWS)}; default: rigid)",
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
        help=f"method for phi' (choices: {_choices(METHODS)}; default: auto, the most "
        "accurate available for the law and kinematics)",
    )
    a.add_argument(
        "--rtol",
        type=_real(0, 1, lo_open=True, hi_open=True),
        help="also evaluate this wall's wall model built for this relative tolerance (what "
        "export writes), with its certified error",
    )
    a.add_argument("--json", action="store_true", help="print one JSON object (null for r = +-inf)")
    _quiet_argument(a)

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
    a.add_argument("--json-file", type=Path, metavar="FILE", help="write the results as JSON")
    a.add_argument("--c", type=Path, metavar="FILE", help="write C99 functions")
    a.add_argument("--fortran", type=Path, metavar="FILE", help="write Fortran functions")
    a.add_argument(
        "--mu", type=_real(0), help="friction >= 0; with --e-w: print MFiX's PHIP0 line for the law"
    )
    a.add_argument("--e-w", type=_real(0, 1), help="restitution in [0, 1]; goes with --mu")
    a.add_argument("--json", action="store_true", help="print the results as JSON")
    _quiet_argument(a)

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
    _bench_arguments(a)

    a = sub.add_parser(
        "scene",
        help="the cheapest phi' model meeting a tolerance for one wall, every candidate listed",
        description="Choose the cheapest way to compute phi'(r) that meets a tolerance for one "
        "wall: every candidate (Eq. 43, the surrogate, a wall model, exact, quadrature) with "
        "its max relative error over r in [0, inf) and its speed.",
    )
    _wall_arguments(a, "relative tolerance on phi' over r in [0, inf), in (0, 1) (default: 1e-10)")
    a.add_argument("--json", action="store_true", help="print one JSON object")
    _quiet_argument(a)

    a = sub.add_parser(
        "export",
        help="write one wall's model as Fortran (MFiX PHIP_JJ arguments), C or an OpenFOAM library",
        description="Build the wall model of one wall (jaxbc.wall_model) and write it as a "
        "Fortran module jaxbc_wall (jaxbc_phip(uslip, g_theta)), a C function, and/or the "
        "source of an OpenFOAM v1912 library of wall conditions (docs/export.md).",
    )
    _wall_arguments(a, "relative tolerance of the wall model, in (0, 1) (default: 1e-10)")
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
    _quiet_argument(a)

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
        help=f"figure names (choices: {_choices(FIGURE_NAMES)}; default: all)",
    )
    a.add_argument("--json", action="store_true", help="print the files written as JSON")
    _quiet_argument(a)
    return p


def table_arguments(p):
    """The options of `python -m jaxbc table` (and of `python -m jaxbc.table`)."""
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    _quiet_argument(p)
    return p


def _number(x):
    """A float for JSON: `None` where it is not finite (JSON has no inf or NaN)."""
    x = float(x)
    return x if math.isfinite(x) else None


def _needs_matplotlib(option):
    if find_spec("matplotlib") is None:
        raise UsageError(f"{option} needs matplotlib, which is not installed: {NOTEBOOKS_EXTRA}")


# ---- phi


def _check_phi(args):
    args.k = _k_of(args)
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
            f"--kinematics {args.kinematics} (it supports laws {_choices(rule['laws'])} with "
            f"kinematics {_choices(rule['kinematics'])}); available here: auto, {_choices(able)}."
        )
    hi, hi_open = rule["k_max"].get(args.law, math.inf), rule["k_max_open"]
    if args.k > hi or (hi_open and args.k == hi):
        raise UsageError(
            f"--method {args.method}: k = 3.5 mu (1 + e_w) must lie in "
            f"{_interval(0.0, hi, hi_open=hi_open)} for method {name} with law {args.law}; got "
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
            f"{_interval(0.0, WALL_MODEL_K_MAX)}, the walls a wall model is built for; for such "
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


def build_wall_model(law, kinematics: str, rtol: float, prog: str):
    """`jaxbc.wall_model(law, kinematics=kinematics, rtol=rtol)`, its refusal a usage error.

    The library declines a wall model with `ValueError` when `rtol` is below what the accurate
    method can certify or the build cannot reach it for this wall: the arguments ask for it,
    so it is reported as one line (status 2) naming `--rtol`.

    Parameters
    ----------
    law : collision law
        The wall's law (`jaxbc.RigidBody` or `jaxbc.WuEtAl`).
    kinematics : {"planar", "full"}
        As for `jaxbc.wall_model`.
    rtol : float
        Relative tolerance, in `(0, 1)`.
    prog : str
        The command, for the message (`"python -m jaxbc export"`).

    Returns
    -------
    jaxbc.WallModel

    Raises
    ------
    UsageError
        Where `jaxbc.wall_model` declines (`ValueError`); any other exception propagates.
    """
    import jaxbc

    try:
        return jaxbc.wall_model(law, kinematics=kinematics, rtol=rtol)
    except ValueError as e:
        wall = f"k = {float(law.k):.4g} (--mu, --e-w)"
        raise UsageError(
            f"--rtol {rtol:g}: no wall model for this wall, {wall}: {e}", prog=prog
        ) from None


# ---- refit


def _check_refit(args):
    if (args.mu is None) != (args.e_w is None):
        missing = "--e-w" if args.e_w is None else "--mu"
        raise UsageError(f"--mu and --e-w go together (MFiX PHIP0 line): give {missing} too.")
    if args.mu is not None:
        _k_of(args)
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


def _check_bench(args):
    check_outputs([("--json-file", args.json_file), ("--png", args.png)])
    if args.png is not None:
        _needs_matplotlib("--png")


def _run_bench(args):
    from jaxbc.apps import bench

    return bench.execute(args)


def _check_scene(args):
    args.k = _k_of(args)  # a wall beyond WALL_MODEL_K_MAX: its wall model is listed as not built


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
    args.k = _k_of(args)
    _check_wall_model_k(args)
    outputs = _export_outputs(args)
    if args.openfoam is None and all(path is None for _, path in outputs):
        raise UsageError(
            "give " + ", ".join(f"{o} FILE" for o, _ in outputs) + " and/or --openfoam DIR."
        )
    dirs = [] if args.openfoam is None else [("--openfoam", args.openfoam)]
    check_outputs(outputs, dirs)


def _run_export(args):
    from jaxbc.apps import scene

    return scene.execute_export(args)


def _check_figures(args):
    _needs_matplotlib("figures")  # before the directory is created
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
    "bench": (_check_bench, _run_bench),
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
    parser = _Parser(prog=prog, description=description)
    parser.add_argument("--version", action=_Version, help="print the version and exit")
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
