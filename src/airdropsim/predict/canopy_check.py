"""Is the canopy the one the predictor flies?  Its drag area, measured from the stream.

The predictor takes the canopy stage from the scenario's trigger rules
(``predict/stages.py``); a reefing cutter that did not fire, a main that opened early or
a canopy that did not inflate fully are not in those rules.  The stream measures what
the canopy does.  Over the last ``window`` seconds of estimates a straight line is
fitted to each axis of the UAV's ground velocity: its mean ``v`` and slope ``a``.  The
aerodynamic force on the hanging system is then, from its momentum balance,
``D = m (a - g)``, with ``m`` its mass and ``g = (0, -g, 0)``.  Its airspeed is
``|v - w|``, against the horizontal wind estimate ``w``.  So the system's drag area is

    C_D S = 2 |D| / (rho |v - w|^2).

It is compared with what each stage would give, ``models.pointmass.drag_area`` of the
stage's parameters: the canopy's C_D0 S0 plus the UAV's axial drag.

*Uncertainty.*  In steady descent ``|D| = m g`` whatever the canopy, so the measurement
is that of the airspeed, and an airspeed error ``dV`` is ``2 dV / V`` in
``ln(C_D S)``.  The airspeed is uncertain by the turbulence (the vertical gust is not
in the wind estimate, and over a one-second window it is nearly constant: its
correlation time is ``L / V``, tens of seconds), by the wind estimate and by the fit's
own noise.  A floor of :data:`MODEL_SIGMA` in ``ln(C_D S)`` adds what the balance leaves
out: the canopy's apparent mass while it decelerates, the UAV's swing about the
system's mass centre and the drag coefficient's dispersion.  So
``sigma^2 = MODEL_SIGMA^2 + (2 sigma_V / V)^2``, with ``sigma_V^2`` the Dryden gust
variance, the wind estimate's covariance along the airspeed and the fit's noise.

*Each stage judged at the airspeeds it implies.*  The airspeed error ``sigma_V`` is
in m/s, and a stage implies its own airspeed: at the measured force,
``V_k = V sqrt(C_D S / (C_D S)_k)``.  Under stage ``k`` the airspeed residual is
``V - V_k``, of sd ``sigma_V``; in ``ln(C_D S)`` that residual is
``2 ln(V / V_k)``, so its sd is ``2 sigma_V / L_k`` with ``L_k = (V - V_k) /
ln(V / V_k)``, the logarithmic mean of the two airspeeds (``V`` when they agree).  So
``sigma_k = sqrt(MODEL_SIGMA^2 + (2 sigma_V / L_k)^2)``, and without the floor the test
is exactly ``|V - V_k| <= sigmas sigma_V``, alike for a stage above or below the
measured drag area.  Judged at the measured airspeed instead, a downdraft (the vertical
gust is not in the wind estimate) made the system fall faster through the air it was
measured against and shrank the sigma it was judged with: on 50 truth flights in
moderate turbulence, 38 updates of 3 nominal flights were found inconsistent that way;
judged at ``V_k`` alone, an updraft did the same from the other side (14 updates of one
flight), and a canopy that collapsed (a small force, so a small ``V_k`` and a large
sigma) could pass (2026-12-18, docs/canopy_check.md).

*The limit for a collapse.*  A canopy that collapsed leaves a small force, so every
stage's ``V_k`` is small, and the distance of a stage tends to ``V / sigma_V`` as the
measured drag area goes to zero: a collapse is flagged once the system's airspeed is
``sigmas sigma_V`` above the stages' (at the full canopy's 12 m/s, within moderate
turbulence's 2.4 m/s sd, but not within severe turbulence's 4.2 m/s until the falling
system has sped up to about 16 m/s).  That is the Gaussian airspeed error taken at its
word; the acceleration itself, which a collapse makes large, is not tested.

The stage flown is *inconsistent* with the stream when its drag area lies more than
``sigmas`` of its sigma from the measured one in ``ln(C_D S)``; the reason names the stage
that lies nearest (a reefing cutter that did not fire: the reefed stage), or none (a
canopy that collapsed or did not fill).  The check is made only once the whole window
lies after the stage flown is fully open (its filling, from its trigger; the first
stage's from line stretch), so a filling is not judged; the deceleration after it is
in the balance.  It needs three estimates in the window: a window shorter than two
estimate intervals (1 s at the default, so telemetry below 2 Hz) leaves it unchecked.

*What the predictor does with it* (``predict/predictor.py``).  When the stage of the
rules is inconsistent and another stage is consistent (within ``sigmas`` of the
measured drag area), the predictor follows the stream: its samples fly that stage
(``predict/stages.py``, ``StageTracker.follow``; ``follow_canopy``).  When no stage is
consistent (a canopy that collapsed or did not fill), or following is off, an
inconsistent canopy turns the advice into ``wait`` with the measured and expected drag
areas as the reason (never ``cut`` on a canopy the stream contradicts).

References
----------
Knacke, T. W., "Parachute Recovery Systems Design Manual", NWC TP 6575, 1992, ch. 5
(the drag area of a descending system from its steady descent rate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "CALM_AIR_CAVEAT",
    "MODEL_SIGMA",
    "CanopyCheck",
    "advice",
    "judge",
    "measure_drag_area",
    "stage_sigmas",
]

#: Floor of the standard deviation of ln(C_D S) measured (module docstring): the
#: apparent mass, the UAV's swing and the drag coefficient's dispersion (about 5 %,
#: ``parachute.drag_coefficient`` in the reference dispersion), together about 10 %.
MODEL_SIGMA = 0.10


@dataclass(frozen=True)
class CanopyCheck:
    """The stream's drag area against the stage the samples fly.

    Attributes
    ----------
    measured : float
        Drag area of the system measured from the window, m^2 (NaN: not checked).
    sigma : float
        Its standard deviation in ln(C_D S) at the measured airspeed (NaN: not
        checked); :func:`judge` scales it to each stage's airspeed.
    sigma_flown : float
        The standard deviation under the stage flown (:func:`stage_sigmas`; NaN: not
        checked).
    expected : float
        The drag area of the stage flown, m^2.
    flown : int
        The stage the samples fly (0: the single canopy).
    match : int
        The stage nearest the measured drag area in units of each stage's own sigma
        (the one flown unless another is strictly nearer; -1: not checked).
    consistent : bool
        False when the stage flown is more than ``sigmas`` of ``sigma_flown`` off.
    """

    measured: float
    sigma: float
    sigma_flown: float
    expected: float
    flown: int
    match: int
    consistent: bool

    @classmethod
    def unchecked(cls, expected: float, flown: int) -> CanopyCheck:
        return cls(math.nan, math.nan, math.nan, float(expected), int(flown), -1, True)


def measure_drag_area(
    t: np.ndarray,
    v_ground: np.ndarray,
    mass: float,
    gravity: float,
    rho: float,
    wind: np.ndarray,
    wind_cov: np.ndarray,
    gust_sigma: float,
) -> tuple[float, float]:
    """``(C_D S, sigma of its log)`` of the window ``(t, v_ground)`` (module docstring).

    Parameters
    ----------
    t : array (n,)
        Estimate times of the window, s (n >= 3).
    v_ground : array (n, 3)
        The UAV's ground velocities, ground axes, m/s.
    mass : float
        The hanging system's mass, kg.
    gravity : float
        m/s^2.
    rho : float
        Air density at the UAV, kg/m^3.
    wind : array (3,)
        Wind estimate, ground axes, m/s.
    wind_cov : array (2, 2)
        Its covariance on the horizontal axes (x, z), m^2/s^2: it enters the airspeed
        along the airspeed's direction, ``u' Sigma u``.
    gust_sigma : float
        The gusts' standard deviation (Dryden), m/s: any direction, vertical included.

    Returns
    -------
    (float, float)
        NaN, NaN when the window has fewer than 3 estimates or no airspeed.
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(v_ground, dtype=float).reshape(-1, 3)
    if t.size < 3:
        return math.nan, math.nan
    dt = t - t.mean()
    spread = float(dt @ dt)
    if spread <= 0.0:
        return math.nan, math.nan
    v_mean = v.mean(axis=0)
    slope = (dt @ (v - v_mean)) / spread
    residual = v - v_mean - np.outer(dt, slope)
    noise = math.sqrt(float((residual**2).sum()) / max(3 * (t.size - 2), 1) / t.size)
    force = mass * (slope - np.array([0.0, -gravity, 0.0]))
    v_air = v_mean - np.asarray(wind, dtype=float)
    speed2 = float(v_air @ v_air)
    if speed2 <= 0.0 or rho <= 0.0:
        return math.nan, math.nan
    area = 2.0 * float(np.linalg.norm(force)) / (rho * speed2)
    u = v_air[[0, 2]] / math.sqrt(speed2)  # the airspeed's direction, horizontal part
    var_wind = float(u @ np.asarray(wind_cov, dtype=float) @ u)
    sigma_v = math.sqrt(gust_sigma**2 + var_wind + noise**2)
    return area, math.hypot(MODEL_SIGMA, 2.0 * sigma_v / math.sqrt(speed2))


def stage_sigmas(measured: float, sigma: float, areas: np.ndarray) -> np.ndarray:
    """The log sigma of ``measured`` (m^2; ``sigma`` its log sigma at the measured
    airspeed ``V``, at least :data:`MODEL_SIGMA` as :func:`measure_drag_area` gives it)
    under each stage of drag ``areas`` (m^2), at the logarithmic mean of ``V`` and the
    stage's airspeed ``V_k`` (module docstring).

    With the airspeed term ``2 sigma_V / V = sqrt(sigma^2 - MODEL_SIGMA^2)`` and
    ``x = ln(V / V_k) = ln(area / measured) / 2``, the logarithmic mean is
    ``L_k = V (1 - exp(-x)) / x`` (``V`` at ``x = 0``), and the sigma
    ``sqrt(MODEL_SIGMA^2 + (2 sigma_V / L_k)^2)``.
    """
    airspeed_term = math.sqrt(max(sigma * sigma - MODEL_SIGMA * MODEL_SIGMA, 0.0))
    x = 0.5 * (np.log(np.asarray(areas, dtype=float)) - math.log(measured))
    safe = np.where(x == 0.0, 1.0, x)
    ratio = np.where(x == 0.0, 1.0, -np.expm1(-safe) / safe)  # L_k / V
    return np.hypot(MODEL_SIGMA, airspeed_term / ratio)


def judge(
    measured: float, sigma: float, areas: np.ndarray, flown: int, sigmas: float
) -> CanopyCheck:
    """The :class:`CanopyCheck` of ``measured`` (m^2; ``sigma``, its log sigma at the
    measured airspeed) against the stages' drag ``areas`` (m^2), each with its own
    sigma (:func:`stage_sigmas`), ``flown`` the stage the samples fly."""
    areas = np.asarray(areas, dtype=float)
    if not (math.isfinite(measured) and measured > 0.0 and math.isfinite(sigma)):
        return CanopyCheck.unchecked(areas[flown], flown)
    each = stage_sigmas(measured, sigma, areas)
    off = np.abs(np.log(areas) - math.log(measured)) / each
    # the stage flown where no other is strictly nearer (ties: the one flown)
    match = flown if off[flown] <= off.min() else int(np.argmin(off))
    consistent = bool(off[flown] <= sigmas)
    return CanopyCheck(
        float(measured), float(sigma), float(each[flown]), float(areas[flown]), int(flown),
        match, consistent,
    )  # fmt: skip


#: What an inconsistent canopy's reason adds when the scenario has no turbulence: the
#: check then allows no vertical gust, and over a one-second window a vertical gust and
#: another canopy look alike (module docstring).  Replayed with the calm reference
#: scenario, 12 truth flights in moderate turbulence had 107 of 334 checked estimates
#: inconsistent, against 6 with the flights' own turbulence (2026-12-18,
#: docs/canopy_check.md).
CALM_AIR_CAVEAT = (
    "judged in calm air (the scenario has no turbulence, and a vertical gust reads as "
    "another canopy: set wind.turbulence if the flight is in turbulence)"
)


def advice(
    check: CanopyCheck, names: list[str], rec: str, why: str, calm: bool = False
) -> tuple[str, str]:
    """The samples' recommendation ``(rec, why)``, made ``wait`` with the check as its
    reason when the canopy is inconsistent (an ``abort`` stays); ``names``: the stages'
    names (one for the single canopy); ``calm``: the check allowed no gust (the reason
    then says so, :data:`CALM_AIR_CAVEAT`)."""
    if check.consistent or rec == "abort":
        return rec, why
    seen = f"measured C_D S {check.measured:.3g} m^2 ({check.sigma_flown:.2f} log sd)"
    if check.match != check.flown:
        seen += f" is stage {names[check.match]!r}'s, not {names[check.flown]!r}'s"
    elif len(names) > 1:
        seen += f" is no stage's: not {names[check.flown]!r}'s"
    else:
        seen += " is not the canopy's"
    seen += f" {check.expected:.3g} m^2 that the samples fly"
    if calm:
        seen += f", {CALM_AIR_CAVEAT}"
    return "wait", f"canopy: {seen}; {why}"
