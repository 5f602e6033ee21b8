"""The distributions of a dispersion spec, each with its inverse cumulative distribution.

``normal``, ``uniform``, ``truncnormal``, ``circnormal`` and ``independent``, as pydantic
models discriminated by ``dist`` (:data:`Distribution`); each maps an array of uniform
variates ``u`` and the nominal value to draws elementwise (``ppf``: the draws of one
spec entry for a chunk of samples at once, each element exactly what the scalar formula
gives) and prints itself in the short form the spec accepts.  The spec that uses them
and how samples draw are described in :mod:`airdropsim.scenario.dispersion`.

References
----------
Devroye, L., *Non-Uniform Random Variate Generation*, Springer, 1986, ch. 2 (inversion);
the truncated normal by inversion in its left tail, where the normal CDF keeps its
relative precision.
"""

from __future__ import annotations

from abc import abstractmethod
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = [
    "CircNormal",
    "Distribution",
    "Independent",
    "Normal",
    "TruncNormal",
    "Uniform",
    "ndtr",
    "ndtri",
]


def ndtr(x: Any) -> Any:
    """Standard normal CDF (``scipy.special.ndtr``, imported on first use), elementwise."""
    from scipy.special import ndtr as f

    return f(x)


def ndtri(p: Any) -> Any:
    """Standard normal quantile (``scipy.special.ndtri``, imported on first use),
    elementwise."""
    from scipy.special import ndtri as f

    return f(p)


def _clip(x: Any, lo: float, hi: float) -> Any:
    """``min(max(x, lo), hi)`` elementwise, keeping ``x`` on ties (as Python's min/max)."""
    import numpy as np

    y = np.where(lo > x, lo, x)
    return np.where(hi < y, hi, y)


class _Dist(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @abstractmethod
    def to_text(self) -> str:
        """The distribution as spec text, e.g. ``normal(nominal, 0.5)``."""


def _num(x: float | str) -> str:
    return x if isinstance(x, str) else repr(float(x))


class Normal(_Dist):
    """Gaussian ``normal(mean, sd)``; ``mean = "nominal"`` takes the scenario's value."""

    dist: Literal["normal"] = "normal"
    mean: float | Literal["nominal"] = "nominal"
    sd: float = Field(ge=0)

    def to_text(self) -> str:
        return f"normal({_num(self.mean)}, {_num(self.sd)})"

    def ppf(self, u: Any, nominal: float) -> Any:
        mu = nominal if self.mean == "nominal" else float(self.mean)
        return mu + self.sd * ndtri(u)


class Uniform(_Dist):
    """Uniform ``uniform(lo, hi)`` on ``[lo, hi)``."""

    dist: Literal["uniform"] = "uniform"
    lo: float
    hi: float

    @model_validator(mode="after")
    def _ordered(self) -> Uniform:
        if not self.lo < self.hi:
            raise ValueError(f"lo ({self.lo:g}) must be below hi ({self.hi:g})")
        return self

    def to_text(self) -> str:
        return f"uniform({_num(self.lo)}, {_num(self.hi)})"

    def ppf(self, u: Any, nominal: float) -> Any:
        return self.lo + (self.hi - self.lo) * u


class TruncNormal(_Dist):
    """Gaussian about ``mean`` (default ``"nominal"``) truncated to ``[lo, hi]``."""

    dist: Literal["truncnormal"] = "truncnormal"
    sd: float = Field(ge=0)
    lo: float
    hi: float
    mean: float | Literal["nominal"] = "nominal"

    @model_validator(mode="after")
    def _ordered(self) -> TruncNormal:
        if not self.lo < self.hi:
            raise ValueError(f"lo ({self.lo:g}) must be below hi ({self.hi:g})")
        return self

    def to_text(self) -> str:
        mean = "" if self.mean == "nominal" else f", mean={_num(self.mean)}"
        return f"truncnormal(sd={_num(self.sd)}, lo={_num(self.lo)}, hi={_num(self.hi)}{mean})"

    def check_mass(self, nominal: float) -> None:
        """The truncation interval must hold some probability (about 1e-12 at least)."""
        mu = nominal if self.mean == "nominal" else float(self.mean)
        if self.sd == 0.0:
            if not self.lo <= mu <= self.hi:
                raise ValueError(
                    f"with sd = 0 the mean ({mu:g}) must lie in [lo, hi] = "
                    f"[{self.lo:g}, {self.hi:g}]"
                )
            return
        a, b = (self.lo - mu) / self.sd, (self.hi - mu) / self.sd
        if a > 0:  # mirror into the left tail, where ndtr keeps its precision
            a, b = -b, -a
        if not float(ndtr(b)) - float(ndtr(a)) > 1e-12:
            raise ValueError(
                f"[lo, hi] = [{self.lo:g}, {self.hi:g}] lies too far out in the tail of "
                f"the normal about {mu:g} with sd {self.sd:g}"
            )

    def ppf(self, u: Any, nominal: float) -> Any:
        import numpy as np

        mu = nominal if self.mean == "nominal" else float(self.mean)
        if self.sd == 0.0:
            return np.full(np.shape(u), mu)
        a, b = (self.lo - mu) / self.sd, (self.hi - mu) / self.sd
        mirrored = a > 0
        if mirrored:  # right tail: draw -x from the mirrored (left-tail) problem
            a, b, u = -b, -a, 1.0 - u
        fa, fb = float(ndtr(a)), float(ndtr(b))
        z = _clip(ndtri(fa + u * (fb - fa)), a, b)  # rounding at the ends
        if mirrored:
            z = -z
        return _clip(mu + self.sd * z, self.lo, self.hi)


class CircNormal(_Dist):
    """Gaussian about ``mean`` (default ``"nominal"``) wrapped onto the circle, in degrees.

    For a heading: a draw ``mean + sd z`` is reported in ``[-180, 180)`` deg, so a
    heading near the ends of the range never falls outside the schema's bounds.
    """

    dist: Literal["circnormal"] = "circnormal"
    sd: float = Field(ge=0, le=360)
    mean: float | Literal["nominal"] = "nominal"

    def to_text(self) -> str:
        mean = "" if self.mean == "nominal" else f", mean={_num(self.mean)}"
        return f"circnormal(sd={_num(self.sd)}{mean})"

    def ppf(self, u: Any, nominal: float) -> Any:
        mu = nominal if self.mean == "nominal" else float(self.mean)
        return (mu + self.sd * ndtri(u) + 180.0) % 360.0 - 180.0


class Independent(_Dist):
    """``independent()``: a seed of its own for every sample (integer ``*_seed`` keys)."""

    dist: Literal["independent"] = "independent"

    def to_text(self) -> str:
        return "independent()"

    def ppf(self, u: Any, nominal: float) -> Any:
        import numpy as np

        return np.trunc(u * 2.0**53)  # whole numbers below 2**53: exact in float64


Distribution = Annotated[
    Normal | Uniform | TruncNormal | CircNormal | Independent, Field(discriminator="dist")
]
