"""Apparent (added) mass of a round canopy.

RocketPy's model (``rocketpy/simulation/flight.py``, after Guglieri 2012, IJAE
2012:182907): the air entrained by the canopy is ``k_a rho (2/3) pi R^3`` (a
hemisphere of radius R = D0/2), with the porosity correction
``k_a = 1.068 (1 - 1.465 p - 0.25975 p^2 + 1.2626 p^3)``, applied isotropically.

The apparent moment of inertia is not given by that model.  We take the inertia of
the entrained hemisphere of air about the canopy centre: ``2/5 m_a R^2`` about the axis
and ``83/320 m_a R^2`` transverse (solid hemisphere about its centroid), scaled by a
scenario factor.  It is a stated modelling choice, kept changeable.
"""

from __future__ import annotations

import math

import numba


@numba.njit(cache=True, nogil=True)
def porosity_factor(porosity):
    """``k_a(p)``, dimensionless (RocketPy's polynomial)."""
    p = porosity
    return 1.068 * (1.0 - 1.465 * p - 0.25975 * p * p + 1.2626 * p * p * p)


@numba.njit(cache=True, nogil=True)
def apparent_mass(rho, diameter, porosity):
    """Apparent mass ``k_a rho 2/3 pi R^3``, kg."""
    r = 0.5 * diameter
    return porosity_factor(porosity) * rho * (2.0 / 3.0) * math.pi * r * r * r


@numba.njit(cache=True, nogil=True)
def apparent_inertia(m_added, diameter, factor):
    """(axial, transverse) apparent inertia about the canopy centre, kg m^2."""
    r = 0.5 * diameter
    return factor * 0.4 * m_added * r * r, factor * (83.0 / 320.0) * m_added * r * r
