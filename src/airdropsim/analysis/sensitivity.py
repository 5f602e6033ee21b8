"""Normalised sensitivity coefficients ``S = d ln y / d ln p`` over a sweep grid.

Finite differences in log space along each swept axis (second-order central
differences inside the grid, one-sided at its edges, ``numpy.gradient``).  The
paper states that the release coordinates' sensitivity to the ejection speed falls
below 5 % for D >= 1.0 m (Guo et al. 2026, "Parachute jettison points selection").
"""

from __future__ import annotations

import numpy as np

from airdropsim.results.sweep import SweepResult


def normalised_sensitivity(result: SweepResult, output: str, wrt: str) -> np.ndarray:
    """``d ln(output) / d ln(wrt)`` on the case grid (NaN where undefined).

    Parameters
    ----------
    result : SweepResult
        A sweep with at least two values of ``wrt``.
    output : str
        A table column, e.g. ``release_x`` or ``release_drop``.
    wrt : str
        A swept key (dotted or alias).
    """
    keys = list(result.axes)
    aliases = {"horizontal_speed": "deployment.horizontal_speed", "diameter": "parachute.diameter"}
    key = aliases.get(wrt, wrt)
    if key not in keys:
        raise ValueError(f"{wrt!r} is not a swept key (swept: {keys})")
    axis = keys.index(key)
    p = np.asarray(result.axes[key], dtype=float)
    if len(p) < 2:
        raise ValueError(f"{wrt!r} needs at least two values for a sensitivity")
    y = result.grid(output)
    with np.errstate(invalid="ignore", divide="ignore"):
        log_y = np.where(y > 0, np.log(np.where(y > 0, y, 1.0)), np.nan)
    return np.gradient(log_y, np.log(p), axis=axis)
