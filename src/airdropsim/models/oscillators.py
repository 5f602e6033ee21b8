"""The table by which a model declares damped linear oscillators in its state.

A model whose state holds lightly damped linear oscillators,
``q'' = -2 zeta w q' - w^2 q + F``, lists them (``oscillators(t, y, p, env, osc, work) -> m``,
one of the registry's compiled exports) so that the compiled integrator can propagate
their linear part exactly (``integrate/lawson.py``).  Per oscillator, in :data:`OSC`:
the state row of ``q``, the row of ``q'``, the natural frequency ``w`` (rad/s) and the
damping ratio ``zeta`` (-), taken at the state given.  A model without any returns 0.
"""

from __future__ import annotations

from airdropsim.physics.layout import Layout

__all__ = ["MAX_OSCILLATORS", "OSC", "OSC_SIZE", "OS_OMEGA", "OS_Q", "OS_QD", "OS_ZETA"]

OSC = Layout()
OS_Q = OSC.add("q_row")
OS_QD = OSC.add("qd_row")
OS_OMEGA = OSC.add("omega")  # rad/s
OS_ZETA = OSC.add("zeta")  # -
OSC_SIZE = OSC.size
#: The most oscillators a model may declare.
MAX_OSCILLATORS = 8
