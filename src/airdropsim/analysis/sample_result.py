"""One Monte Carlo sample's result row (the columns of ``results.campaign.SAMPLE_COLUMNS``).

Shared by the pipelines of ``analysis/montecarlo.py`` (descent and folded fall) and
``analysis/mission_samples.py`` (the whole mission): a sample is a dict of every column
but ``index``, NaN until a stage fills it, with a status ``"ok"`` or
``"<category>: <reason>"``.
"""

from __future__ import annotations

import math
from typing import Any

from airdropsim.results.campaign import SAMPLE_COLUMNS

__all__ = ["FLOAT_KEYS", "RESULT_KEYS", "empty_result", "fail"]

RESULT_KEYS = [k for k in SAMPLE_COLUMNS if k != "index"]
FLOAT_KEYS = [
    k for k in RESULT_KEYS if k not in ("status", "failure") and not k.endswith("evaluations")
]


def empty_result() -> dict[str, Any]:
    """A sample that no stage has filled yet (status ``ok``, every value NaN)."""
    out: dict[str, Any] = dict.fromkeys(FLOAT_KEYS, math.nan)
    out["descent_rhs_evaluations"] = 0
    out["fall_rhs_evaluations"] = 0
    out["status"] = "ok"
    out["failure"] = ""
    return out


def fail(res: dict[str, Any], category: str, reason: str) -> None:
    """Mark ``res`` failed: ``status = "<category>: <reason>"`` on one line."""
    res["failure"] = category
    res["status"] = f"{category}: {' '.join(str(reason).split())}"
