"""airdropsim.telemetry: the estimates a flight controller reports (docs/telemetry.md).

Readers and writers of the estimates (CSV, MAVLink tlog and live UDP, PX4 ULog), the
frames and noise of simulated telemetry, and the wind and canopy estimated from the
history.  Imports ``physics`` and ``scenario`` only.
"""
