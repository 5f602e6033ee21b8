"""airdropsim: trajectory simulation of parachute airdrops of tube-launched UAVs.

Implements the 10-DOF Kane multibody model of Guo et al., PLoS One 21(3):e0343305
(2026), with rigid-body and point-mass baselines, release-point selection and
Monte Carlo dispersion.
"""

__version__ = "0.1.0"
