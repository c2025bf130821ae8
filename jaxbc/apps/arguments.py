"""The command line's shared vocabulary: constants, argument types, output-path checks,
progress bars and the one-line usage error of `python -m jaxbc` and of the apps it runs.

Imports only the standard library and :mod:`jaxbc._src.kinematics` (and `tqdm` and JAX inside
the functions that need them), so
that every argument is parsed and checked before JAX is imported; nothing here imports
:mod:`jaxbc.apps.cli`, which imports this module and the apps.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
import tempfile
from importlib.util import find_spec
from pathlib import Path

from jaxbc._src.kinematics import KINEMATICS

PROG = "python -m jaxbc"
LAWS = ("rigid", "wu")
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


class Version(argparse.Action):
    """`--version`: `jaxbc.__version__` (importing `jaxbc` imports no JAX)."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        import jaxbc

        print(f"{parser.prog} {jaxbc.__version__}")
        parser.exit()


class Parser(argparse.ArgumentParser):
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


def interval(lo, hi, lo_open=False, hi_open=False) -> str:
    right = ")" if (hi_open or hi == math.inf) else "]"
    return f"{'(' if lo_open else '['}{lo:g}, {'inf' if hi == math.inf else f'{hi:g}'}{right}"


def real(lo=-math.inf, hi=math.inf, *, lo_open=False, hi_open=False):
    """argparse type: a finite float in an interval (the message states the interval)."""
    bounded = lo > -math.inf or hi < math.inf
    where = interval(lo, hi, lo_open, hi_open)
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


def count(text):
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


def choices(seq):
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


def k_of(args) -> float:
    """`k = (7/2) mu (1 + e_w)` (Eq. 39), refused when it overflows."""
    k = 3.5 * args.mu * (1.0 + args.e_w)
    if not math.isfinite(k):
        raise UsageError(
            f"--mu {number(args.mu)} makes k = 3.5 mu (1 + e_w) overflow (the largest float is "
            f"{sys.float_info.max:.3g})."
        )
    return k


def wall_arguments(parser, rtol_help, rtol_default=1e-10):
    """The wall of `scene`, `export` (and `phi`): law, kinematics, mu, e_w, rtol."""
    parser.add_argument(
        "--law",
        default="rigid",
        choices=LAWS,
        metavar="LAW",
        help=f"collision law (choices: {choices(LAWS)}; default: rigid)",
    )
    parser.add_argument(
        "--kinematics",
        default="planar",
        choices=KINEMATICS,
        metavar="KIN",
        help="with or without the planar step of Eq. 40 (choices: planar, full; default: planar)",
    )
    parser.add_argument("--mu", type=real(0), required=True, help="particle-wall friction, >= 0")
    parser.add_argument(
        "--e-w", type=real(0, 1), required=True, help="particle-wall restitution, in [0, 1]"
    )
    parser.add_argument(
        "--rtol",
        type=real(0, 1, lo_open=True, hi_open=True),
        default=rtol_default,
        help=rtol_help,
    )


def quiet_argument(p):
    """`--quiet`, the same for every command."""
    p.add_argument(
        "--quiet", action="store_true", help="no progress bar or notes on stderr, errors only"
    )


def bench_arguments(p):
    p.add_argument(
        "--quick",
        action="store_true",
        help="small sizes, default nodes only, no quadax row (well under a minute)",
    )
    p.add_argument(
        "--points", type=count, help="points for the throughputs (default 1e6; 5e3 with --quick)"
    )
    p.add_argument("--repeats", type=count, help="timed runs per row (default 5; 3 with --quick)")
    p.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object (rows, summary, notes) on stdout; the table goes to stderr",
    )
    p.add_argument("--json-file", type=Path, metavar="FILE", help="also write the JSON to FILE")
    p.add_argument(
        "--png", type=Path, metavar="FILE", help="plot speed against error (needs matplotlib)"
    )
    quiet_argument(p)
    return p


def table_arguments(p):
    """The options of `python -m jaxbc table` (and of `python -m jaxbc.table`)."""
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    quiet_argument(p)
    return p


def needs_matplotlib(option):
    if find_spec("matplotlib") is None:
        raise UsageError(f"{option} needs matplotlib, which is not installed: {NOTEBOOKS_EXTRA}")


def check_bench_outputs(args):
    """The output paths of `bench` (`--json-file`, `--png`), before any work."""
    check_outputs([("--json-file", args.json_file), ("--png", args.png)])
    if args.png is not None:
        needs_matplotlib("--png")


def law_of(name: str, mu: float, e_w: float):
    """The collision law `name` (`"rigid"`, `"wu"`) of a wall, as `--law`, `--mu`, `--e-w` ask."""
    from jaxbc import RigidBody, WuEtAl

    return {"rigid": RigidBody, "wu": WuEtAl}[name](mu, e_w)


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
