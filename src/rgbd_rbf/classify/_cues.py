"""Scale-free form cues: ratios of the signature's own shape numbers (``form_cues=True``).

Another box or another cap of a known category has other sides and other colours, but
often the same *form*: how elongated or flat it is, how its mass fills its box. These
seven numbers are computed from the region's size block (the principal-axes box sides
``s1 >= s2 >= s3``, metres) and its variance-of-mass block (the PCA eigenvalues
``m1 >= m2 >= m3``, m²) and do not change when the object is scaled or recoloured:

=============  ===========================================================================
``s2/s1``      box elongation (1 for a cube's faces, small for a stick)
``s3/s1``      box flatness
``m2/m1``      mass elongation (``1 - linearity`` of the eigenvalues)
``m3/m1``      mass flatness (the eigenvalues' sphericity)
``m_i/s_i²``   fill ratio along each axis (1/12 for a solid slab, larger for a hollow
               shell, smaller for mass concentrated at the centre)
=============  ===========================================================================

They are appended to the 12 input columns as a fifth feature group named ``"form"``
(model columns 12..18), before the log and the scaling: every later step (the log of the
positive columns, the global scaling, the group's own RBF networks, the exemplars) treats
them as it treats any other group.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ._groups import resolve_groups
from ._params import Options

__all__ = ["FORM_CUE_NAMES", "FORM_GROUP", "append_form_cues", "form_columns", "model_groups"]

FORM_CUE_NAMES = ("s2/s1", "s3/s1", "m2/m1", "m3/m1", "m1/s1^2", "m2/s2^2", "m3/s3^2")
FORM_GROUP = "form"
# Denominators below this (a degenerate region: one point, a line of points) are clipped:
# a ratio then is large but finite, never inf or NaN. Far below any real side (m) or m².
_FLOOR = 1e-12
_SIGNATURE_WIDTH = 12


def form_columns(n_inputs: int) -> np.ndarray:
    """Model-space columns of the form group for ``n_inputs`` input columns, ``(7,)`` int64.

    Examples
    --------
    >>> form_columns(12).tolist()
    [12, 13, 14, 15, 16, 17, 18]
    """
    return np.arange(n_inputs, n_inputs + len(FORM_CUE_NAMES), dtype=np.int64)


def check_signature_width(n_inputs: int) -> None:
    """Raise `InputError` unless the input starts with the 12 signature columns the cues read.

    Further columns (other cues of the region) may follow the signature's twelve.

    Examples
    --------
    >>> check_signature_width(12)
    >>> check_signature_width(17)
    """
    if n_inputs < _SIGNATURE_WIDTH:
        raise InputError(
            "form_cues=True computes ratios of the signature's size (columns 0-2) and "
            f"variance-of-mass (columns 3-5) blocks: it needs the 12-column signature; got "
            f"{n_inputs} columns (pass form_cues=False)"
        )


def append_form_cues(X: np.ndarray) -> np.ndarray:
    """Return ``X`` ``(n, F)``, ``F >= 12``, with its seven form cues appended, ``(n, F + 7)``.

    Examples
    --------
    >>> row = np.array([[4.0, 2.0, 1.0, 2.0, 0.5, 0.125, 0, 0, 0, 0, 0, 0]])
    >>> append_form_cues(row)[0, 12:].tolist()
    [0.5, 0.25, 0.25, 0.0625, 0.125, 0.125, 0.125]
    """
    sides, mass = X[:, 0:3], X[:, 3:6]
    first_side = np.maximum(sides[:, :1], _FLOOR)
    first_mass = np.maximum(mass[:, :1], _FLOOR)
    cues = np.hstack(
        [
            sides[:, 1:3] / first_side,
            mass[:, 1:3] / first_mass,
            mass / np.maximum(sides**2, _FLOOR),
        ]
    )
    return np.hstack([X, cues])


def model_groups(options: Options, n_inputs: int) -> tuple[list[np.ndarray], list[str]]:
    """Return the groups of the model columns: the ``groups`` parameter's, then ``"form"``.

    Examples
    --------
    >>> cols, names = model_groups(Options(form_cues=True), 12)
    >>> cols[-1].tolist(), names
    ([12, 13, 14, 15, 16, 17, 18], ['size', 'mass', 'colour_mean', 'colour_var', 'form'])
    """
    cols, names = resolve_groups(options.groups, n_inputs)
    if not options.form_cues:
        return cols, names
    check_signature_width(n_inputs)
    return [*cols, form_columns(n_inputs)], [*names, FORM_GROUP]
