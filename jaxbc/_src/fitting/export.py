"""Export working expressions for codes that cannot call JAX: JSON, C and Fortran snippets.

Every snippet states in its header comment which law, kinematics and reference method it was
fitted for and its measured max relative error against that reference. Exported:

* Eq. 44 (any coefficient set, e.g. a refit from :func:`jaxbc.fit.refit_eq44`) as a function
  `phip0(k)`, with MFiX's `2k/(7 pi)` branch for `k <= 0.2`;
* the surrogate of :mod:`jaxbc.surrogate` as `phip(r, k)`;
* MFiX's `PHIP0` keyword for given `mu` and `e_w`: `phi'(0, k)` of the law instead of
  Eq. 44 (for the rigid body the exact `2 atan(k)/(7 pi)`, docs/model.md; for Wu et al. by
  quadrature).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import Any

import jax
import numpy as np

from jaxbc._src.collision import k_parameter
from jaxbc._src.domain import check_choice, check_range
from jaxbc._src.kinematics import Kinematics, check_kinematics
from jaxbc._src.methods import correlations as _correlations
from jaxbc._src.methods.base import Fit, Surrogate
from jaxbc._src.methods.correlations import EQ44_COEFFICIENTS, phi0_eq44

#: `phi'_0 = 2k/(7 pi)` for `k <= 0.2` in MFiX (one source: jaxbc's Eq. 44 module)
_LINEAR_SLOPE = _correlations.MFIX_LINEAR_SLOPE
_LAWS = ("rigid", "wu")

__all__ = [
    "eq44_c",
    "eq44_fortran",
    "mfix_phip0",
    "surrogate_c",
    "surrogate_fortran",
    "to_json",
]


def _f(v: float) -> str:
    return repr(float(v))


def _fd(v: float) -> str:
    """Fortran double-precision literal."""
    s = f"{float(v):.17e}"
    mant, exp = s.split("e")
    return f"{mant}d{int(exp)}"


def _fitted_for(law, kinematics, reference, max_rel_error, method=None):
    """Header text: what the snippet was fitted for, its error against that reference and the
    range of `k` jaxbc states for `method` (a :class:`jaxbc.methods.Method`) with the law."""
    law = check_choice("law", law, _LAWS)
    kinematics = check_kinematics("planar" if kinematics is None else kinematics)
    if reference is None:
        reference = "exact" if (law, kinematics) == ("rigid", "planar") else "quadrature"
    text = f"Fitted for law = {law}, kinematics = {kinematics}, reference = {reference}."
    if max_rel_error is not None:
        text += f" Max rel. error vs {reference}: {float(max_rel_error):.3g}."
    if method is not None:
        lo, hi = method.k_range(law)
        if math.isfinite(hi):
            text += f" Valid for {lo:g} <= k <= {hi:g} (jaxbc's range for it)."
    return text


def to_json(record: dict[str, Any]) -> str:
    """JSON text of a coefficient record (numpy arrays become lists).

    Parameters
    ----------
    record : dict
        A coefficient record, e.g. :func:`jaxbc.surrogate.surrogate_record`'s (or the one the
        `jaxbc` command line writes): string keys; values JSON types, NumPy or JAX arrays
        (written as nested lists) or NumPy scalars (written as Python numbers), nested
        freely.

    Returns
    -------
    str
        The JSON text (indent 1) with a trailing newline. Non-finite floats are written as
        `NaN` / `Infinity` (Python's :mod:`json` default, not strict JSON).

    Raises
    ------
    TypeError
        For a value of any other type, or a key that is not a string, number, bool or
        `None`.
    ValueError
        For a circular reference in `record`.
    """

    # json itself writes tuples (as lists) and calls conv only for what it cannot write
    def conv(o):
        if isinstance(o, (np.ndarray, jax.Array)):
            return np.asarray(o).tolist()
        if isinstance(o, (np.floating, np.integer)):
            return o.item()
        raise TypeError(f"to_json cannot write a {type(o).__name__}: {o!r}")

    return json.dumps(record, indent=1, default=conv) + "\n"


def eq44_c(
    coefficients: Sequence[float] = EQ44_COEFFICIENTS,
    *,
    max_rel_error: float | None = None,
    name: str = "jaxbc_phip0",
    law: str = "rigid",
    kinematics: Kinematics | None = None,
    reference: str | None = None,
) -> str:
    """C function `double name(double k)`: Eq. 44 with MFiX's `k <= 0.2` branch.

    `phi'_0(k)` (Li & Benyahia 2012, Eq. 44): `2k/(7 pi)` (MFiX's slope) for `k <= 0.2`,
    the polynomial otherwise. `law`, `kinematics` and `reference` (default: `"exact"`
    for the rigid body with the planar step, `"quadrature"` otherwise) say in the header
    comment what the coefficients were fitted for; `max_rel_error`, if given, is their
    measured error against it (the same for :func:`eq44_fortran`, :func:`surrogate_c`,
    :func:`surrogate_fortran`). The header also states jaxbc's range `0 <= k <= 10` for
    Eq. 44. The generated code checks nothing (Eq. 44 turns negative beyond `k = 10`).

    Parameters
    ----------
    coefficients : sequence of float
        Polynomial coefficients of Eq. 44 in `k`, constant term first (default: Eq. 44 of
        Li & Benyahia 2012, :data:`jaxbc.correlations.EQ44_COEFFICIENTS`; or a refit from
        :func:`jaxbc.fit.refit_eq44`), evaluated by Horner's rule for `k > 0.2`. At least one.
    max_rel_error : float, optional
        Measured max relative error of the expression against `reference`; quoted in the
        header comment (3 significant digits) if given.
    name : str
        Name of the generated function, inserted verbatim (not checked: it must be a valid
        identifier of the target language).
    law : {"rigid", "wu"}
        Collision law the coefficients were fitted for (header comment only).
    kinematics : {"planar", "full"}, optional
        Kinematics they were fitted for (header comment only); default `"planar"`.
    reference : str, optional
        Reference method they were measured against; default `"exact"` for `law="rigid"`
        with `kinematics="planar"`, `"quadrature"` otherwise (header comment only).

    Returns
    -------
    str
        C source of the function (C89 and later; no header needed), with a header comment and
        a trailing newline; coefficients written with `repr` (round-trip double precision).

    Raises
    ------
    ValueError
        For an unknown `law` or `kinematics`, or a coefficient or `max_rel_error` that
        cannot be converted to `float`.
    IndexError
        For an empty `coefficients`.
    """
    cs = list(coefficients)
    horner = _f(cs[-1])
    for c in cs[-2::-1]:
        horner = f"({horner} * k + {_f(c)})"
    head = _fitted_for(law, kinematics, reference, max_rel_error, Fit())
    return (
        f"/* phi'_0(k) by Eq. 44 (Li & Benyahia 2012), 2k/(7 pi) for k <= 0.2 as in MFiX.\n"
        f"   {head} */\n"
        f"double {name}(double k)\n{{\n"
        f"    if (k <= 0.2) return {_f(_LINEAR_SLOPE)} * k;\n"
        f"    return {horner};\n}}\n"
    )


def eq44_fortran(
    coefficients: Sequence[float] = EQ44_COEFFICIENTS,
    *,
    max_rel_error: float | None = None,
    name: str = "jaxbc_phip0",
    law: str = "rigid",
    kinematics: Kinematics | None = None,
    reference: str | None = None,
) -> str:
    """Fortran function `name(k)`: Eq. 44 with MFiX's `k <= 0.2` branch.

    The same expression as :func:`eq44_c` (Li & Benyahia 2012, Eq. 44, and `2k/(7 pi)` for
    `k <= 0.2`) as a free-form `pure double precision function`; lines longer than 100
    characters are continued with `&` (comments as comments).

    Parameters
    ----------
    coefficients : sequence of float
        Polynomial coefficients of Eq. 44 in `k`, constant term first (default: Eq. 44 of
        Li & Benyahia 2012, :data:`jaxbc.correlations.EQ44_COEFFICIENTS`; or a refit from
        :func:`jaxbc.fit.refit_eq44`), evaluated by Horner's rule for `k > 0.2`. At least one.
    max_rel_error : float, optional
        Measured max relative error of the expression against `reference`; quoted in the
        header comment (3 significant digits) if given.
    name : str
        Name of the generated function, inserted verbatim (not checked: it must be a valid
        identifier of the target language).
    law : {"rigid", "wu"}
        Collision law the coefficients were fitted for (header comment only).
    kinematics : {"planar", "full"}, optional
        Kinematics they were fitted for (header comment only); default `"planar"`.
    reference : str, optional
        Reference method they were measured against; default `"exact"` for `law="rigid"`
        with `kinematics="planar"`, `"quadrature"` otherwise (header comment only).

    Returns
    -------
    str
        Fortran 90 source of the function, with header comments and a trailing newline;
        coefficients as `d`-exponent double-precision literals (17 significant digits).

    Raises
    ------
    ValueError
        For an unknown `law` or `kinematics`, or a coefficient or `max_rel_error` that
        cannot be converted to `float`.
    IndexError
        For an empty `coefficients`.
    """
    cs = list(coefficients)
    horner = f"({_fd(cs[-1])})"
    for c in cs[-2::-1]:
        # Fortran has no unary operator after a binary one: "+ -c" is written "- c"
        sign = "-" if c < 0 else "+"
        horner = f"({horner}*k {sign} {_fd(abs(c))})"
    lines = [
        "! phi'_0(k) by Eq. 44 (Li & Benyahia 2012), 2k/(7 pi) for k <= 0.2 as in MFiX.",
        "! " + _fitted_for(law, kinematics, reference, max_rel_error, Fit()),
        f"pure double precision function {name}(k)",
        "  implicit none",
        "  double precision, intent(in) :: k",
        "  if (k <= 0.2d0) then",
        f"    {name} = {_fd(_LINEAR_SLOPE)}*k",
        "  else",
        f"    {name} = &",
        f"      {horner}",
        "  end if",
        f"end function {name}",
    ]
    return "\n".join(_wrap_fortran(lines)) + "\n"


def _wrap_fortran(lines, width=100):
    """Free-form lines of at most `width` characters: statements continued with `&`,
    comments continued as comments."""
    out = []
    for line in lines:
        comment = line.lstrip().startswith("!")
        while len(line) > width:
            cut = line.rfind(" ", 0, width - 2)
            out.append(line[:cut] if comment else line[:cut] + " &")
            line = ("! " if comment else "      ") + line[cut + 1 :]
        out.append(line)
    return out


def _surrogate_parts(params):
    A = [float(v) for v in np.ravel(params["A"])]
    C = [[float(v) for v in row] for row in np.asarray(params["C"])]
    return A, C


def surrogate_c(
    params: dict[str, Any],
    *,
    max_rel_error: float | None = None,
    name: str = "jaxbc_phip",
    law: str = "rigid",
    kinematics: Kinematics | None = None,
    reference: str | None = None,
) -> str:
    """C function `double name(double r, double k)`: the surrogate `phi'` (C99, <math.h>).

    The expression :func:`jaxbc.surrogate.surrogate_phi_prime` evaluates, with `r =
    u_sl/sqrt(3 Theta)` and `k = (7/2) mu (1 + e_w)` (Eq. 15). The header comment says what
    the coefficients were fitted for and, for `law="wu"`, jaxbc's range `0 <= k <= 10` of the
    shipped surrogate. The generated code checks nothing (negative `k` gives a negative value).

    Parameters
    ----------
    params : dict
        Surrogate coefficients `{"A": (DA,), "C": (2M-1, DQ+1)}` as
        :func:`jaxbc.surrogate.surrogate_phi_prime` takes them (e.g. the `"params"` of
        :func:`jaxbc.surrogate.load_surrogate` or :func:`jaxbc.surrogate.fit_surrogate`); any
        sequences or arrays of numbers, concrete (converted to `float`). Not otherwise checked:
        `A` and `C` must be non-empty for the generated code to compile.
    max_rel_error : float, optional
        Measured max relative error of the expression against `reference`; quoted in the
        header comment (3 significant digits) if given.
    name : str
        Name of the generated function, inserted verbatim (not checked: it must be a valid
        identifier of the target language).
    law : {"rigid", "wu"}
        Collision law the coefficients were fitted for (header comment only).
    kinematics : {"planar", "full"}, optional
        Kinematics they were fitted for (header comment only); default `"planar"`.
    reference : str, optional
        Reference method they were measured against; default `"exact"` for `law="rigid"`
        with `kinematics="planar"`, `"quadrature"` otherwise (header comment only).

    Returns
    -------
    str
        C99 source of the function (needs `<math.h>` for `sqrt`), with a header comment and
        a trailing newline; coefficients written with `repr` (round-trip double precision).

    Raises
    ------
    KeyError
        If `params` lacks `"A"` or `"C"`.
    ValueError
        For an unknown `law` or `kinematics`, or a coefficient or `max_rel_error` that
        cannot be converted to `float`.
    IndexError
        For an empty `C`.
    """
    A, C = _surrogate_parts(params)
    m = (len(C) + 1) // 2
    L = [
        "/* Effective specularity coefficient phi'(r, k), jaxbc surrogate.",
        "   " + _fitted_for(law, kinematics, reference, max_rel_error, Surrogate()),
        "   r = u/sqrt(3 Theta), k = 3.5 mu (1 + e_w). Needs <math.h>. */",
        f"double {name}(double r, double k)",
        "{",
        f"    static const double A[{len(A)}] = {{{', '.join(map(_f, A))}}};",
        f"    static const double C[{len(C)}][{len(C[0])}] = {{",
    ]
    L += ["        {" + ", ".join(map(_f, row)) + "}," for row in C]
    L += [
        "    };",
        f"    double c[{len(C)}], kc = k < 1e15 ? k : 1e15, h = sqrt(1.0 + kc * kc);",
        "    double w = 1.0 / (1.0 + h), x = kc * w, x2 = x * x, P = 0.0, a, t, z, num, den;",
        f"    for (int j = {len(A) - 1}; j >= 0; --j) P = P * x2 + A[j];",
        "    P = 1.0 + x2 * P;",
        f"    for (int i = 0; i < {len(C)}; ++i) {{",
        "        c[i] = 0.0;",
        f"        for (int j = {len(C[0]) - 1}; j >= 0; --j) c[i] = c[i] * x + C[i][j];",
        "    }",
        "    a = 2.0 * P * w;",
        f"    t = {_f(6.0 / math.pi)} * (r * a) * (r * a);",
        f"    z = (sqrt(1.0 + 1.5 * r * r) - 1.0) * ({_f(2.0 / math.sqrt(math.pi))} * a);",
        "    if (z > 1e6) z = 1e6;",
        f"    num = c[{m - 1}];",
        f"    for (int i = {m - 2}; i >= 0; --i) num = num * z + c[i];",
        f"    den = c[{m - 1}];",
        f"    for (int i = {2 * m - 2}; i >= {m}; --i) den = den * z + c[i];",
        f"    return {_f(4.0 / (7.0 * math.pi))} * x * P * (1.0 + z * num) / (1.0 + z * den)"
        " / sqrt(1.0 + t);",
        "}",
    ]
    return "\n".join(L) + "\n"


def surrogate_fortran(
    params: dict[str, Any],
    *,
    max_rel_error: float | None = None,
    name: str = "jaxbc_phip",
    law: str = "rigid",
    kinematics: Kinematics | None = None,
    reference: str | None = None,
) -> str:
    """Fortran function `name(r, k)`: the surrogate `phi'` (double precision).

    The same expression as :func:`surrogate_c` as a free-form `pure double precision
    function`, the coefficients as `parameter` arrays (`cq` column major); lines longer
    than 100 characters are continued with `&`.

    Parameters
    ----------
    params : dict
        Surrogate coefficients `{"A": (DA,), "C": (2M-1, DQ+1)}` as
        :func:`jaxbc.surrogate.surrogate_phi_prime` takes them (e.g. the `"params"` of
        :func:`jaxbc.surrogate.load_surrogate` or :func:`jaxbc.surrogate.fit_surrogate`); any
        sequences or arrays of numbers, concrete (converted to `float`). Not otherwise checked:
        `A` and `C` must be non-empty for the generated code to compile.
    max_rel_error : float, optional
        Measured max relative error of the expression against `reference`; quoted in the
        header comment (3 significant digits) if given.
    name : str
        Name of the generated function, inserted verbatim (not checked: it must be a valid
        identifier of the target language).
    law : {"rigid", "wu"}
        Collision law the coefficients were fitted for (header comment only).
    kinematics : {"planar", "full"}, optional
        Kinematics they were fitted for (header comment only); default `"planar"`.
    reference : str, optional
        Reference method they were measured against; default `"exact"` for `law="rigid"`
        with `kinematics="planar"`, `"quadrature"` otherwise (header comment only).

    Returns
    -------
    str
        Fortran 90 source of the function, with header comments and a trailing newline;
        coefficients as `d`-exponent double-precision literals (17 significant digits).

    Raises
    ------
    KeyError
        If `params` lacks `"A"` or `"C"`.
    ValueError
        For an unknown `law` or `kinematics`, or a coefficient or `max_rel_error` that
        cannot be converted to `float`.
    IndexError
        For an empty `C`.
    """
    A, C = _surrogate_parts(params)
    m = (len(C) + 1) // 2
    nA, nC, nQ = len(A), len(C), len(C[0])
    cflat = [v for j in range(nQ) for v in (C[i][j] for i in range(nC))]  # column major
    L = [
        "! Effective specularity coefficient phi'(r, k), jaxbc surrogate.",
        "! " + _fitted_for(law, kinematics, reference, max_rel_error, Surrogate()),
        "! r = u/sqrt(3 Theta), k = 3.5 mu (1 + e_w).",
        f"pure double precision function {name}(r, k)",
        "  implicit none",
        "  double precision, intent(in) :: r, k",
        f"  double precision, parameter :: ca({nA}) = (/ " + ", ".join(map(_fd, A)) + " /)",
        f"  double precision, parameter :: cq({nC},{nQ}) = reshape((/ "
        + ", ".join(map(_fd, cflat))
        + f" /), (/ {nC}, {nQ} /))",
        f"  double precision :: cc({nC}), kc, h, w, x, x2, P, a, t, z, num, den",
        "  integer :: i, j",
        "  kc = min(k, 1d15)",
        "  h = sqrt(1d0 + kc*kc)",
        "  w = 1d0/(1d0 + h)",
        "  x = kc*w",
        "  x2 = x*x",
        "  P = 0d0",
        f"  do j = {nA}, 1, -1",
        "    P = P*x2 + ca(j)",
        "  end do",
        "  P = 1d0 + x2*P",
        f"  do i = 1, {nC}",
        "    cc(i) = 0d0",
        f"    do j = {nQ}, 1, -1",
        "      cc(i) = cc(i)*x + cq(i, j)",
        "    end do",
        "  end do",
        "  a = 2d0*P*w",
        f"  t = {_fd(6.0 / math.pi)}*(r*a)**2",
        f"  z = min((sqrt(1d0 + 1.5d0*r*r) - 1d0)*({_fd(2.0 / math.sqrt(math.pi))}*a), 1d6)",
        f"  num = cc({m})",
        f"  do i = {m - 1}, 1, -1",
        "    num = num*z + cc(i)",
        "  end do",
        f"  den = cc({m})",
        f"  do i = {2 * m - 1}, {m + 1}, -1",
        "    den = den*z + cc(i)",
        "  end do",
        f"  {name} = {_fd(4.0 / (7.0 * math.pi))}*x*P*(1d0 + z*num)/(1d0 + z*den)/sqrt(1d0 + t)",
        f"end function {name}",
    ]
    return "\n".join(_wrap_fortran(L)) + "\n"


def mfix_phip0(
    mu: float, e_w: float, *, law: str = "rigid", coefficients: Sequence[float] | None = None
) -> str:
    """MFiX input line setting `PHIP0` to `phi'(0, k)` of the law (not Eq. 44's fit).

    Parameters
    ----------
    mu : float
        Particle–wall friction coefficient, `mu >= 0`.
    e_w : float
        Particle–wall restitution coefficient, `0 <= e_w <= 1`.
    law : {"rigid", "wu"}
        `"rigid"`: the exact `2 atan(k)/(7 pi)` (docs/model.md); `"wu"`: the law of Wu et
        al. by quadrature (planar kinematics, as MFiX's Eq. 43).
    coefficients : sequence, optional
        A refit of Eq. 44 (e.g. :func:`jaxbc.fit.refit_eq44`): its value at `k` is quoted too.

    Returns
    -------
    str
        `"PHIP0 = ..."` with a comment giving `k` and the value and error of Eq. 44 there.

    Raises
    ------
    ValueError
        For `mu`, `e_w` or `law` out of range.
    """
    check_range("mu", mu, 0.0)
    check_range("e_w", e_w, 0.0, 1.0)
    law = check_choice("law", law, _LAWS)
    k = float(k_parameter(float(mu), float(e_w)))
    if law == "rigid":
        value = 2.0 * math.atan(k) / (7.0 * math.pi)
        how = "exact phi'(0,k) = 2 atan(k)/(7 pi)"
    else:
        from jaxbc._src.collision import WuEtAl
        from jaxbc._src.methods.coefficient import effective_specularity

        value = float(
            effective_specularity(np.float64(0.0), law=WuEtAl(mu, e_w), method="quadrature")
        )
        how = "phi'(0,k) of the Wu et al. law by quadrature"

    def rel(v):
        return abs(v / value - 1.0) if value > 0 else 0.0

    eq44 = float(phi0_eq44(np.float64(k)))
    text = (
        f"PHIP0 = {value:.10g}  ! {how}, k = {k:.6g} (mu = {float(mu):g}, e_w = {float(e_w):g}); "
        f"Eq. 44 gives {eq44:.6g} (rel. error {rel(eq44):.2g})"
    )
    if coefficients is not None:
        refit = float(phi0_eq44(np.float64(k), tuple(coefficients)))
        text += f", the refit {refit:.6g} (rel. error {rel(refit):.2g})"
    return text
