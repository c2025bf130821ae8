"""The two kinematics of the average over impacts: with or without the paper's planar step.

`"planar"` takes the step `|(u + C_y, C_z)| ~ |u + C_y|` of Eq. 40 (the paper's closed forms
rest on it); `"full"` averages without it (docs/model.md). Imports nothing of JAX, so that the
command line checks the name before JAX loads.
"""

from __future__ import annotations

from typing import Literal, get_args

__all__ = ["KINEMATICS", "Kinematics", "check_kinematics"]

#: The type of a `kinematics=` argument.
Kinematics = Literal["planar", "full"]

KINEMATICS: tuple[str, ...] = get_args(Kinematics)
"""Every kinematics, in the order of the docs.

Value: `('planar', 'full')`."""


def check_kinematics(kinematics) -> str:
    """`kinematics` itself, if it is one of :data:`KINEMATICS`.

    Raises
    ------
    ValueError
        For anything else, naming the choices.
    """
    if not isinstance(kinematics, str) or kinematics not in KINEMATICS:
        raise ValueError(
            f"unknown kinematics {kinematics!r}; choose one of: "
            + ", ".join(map(repr, KINEMATICS))
            + "."
        )
    return kinematics
