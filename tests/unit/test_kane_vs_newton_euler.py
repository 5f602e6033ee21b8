"""The generated Kane kernels agree with an independent Newton-Euler formulation.

The reference (``tests/reference/newton_euler.py``) uses maximal coordinates with
explicit revolute and spherical joint reactions and shares no code with the sympy
derivation.  Agreement of ``solve(M, f)`` with it at random states checks the
kinematics, the mass distribution, the load application points and the sign and
frame conventions of every load input.
"""

from __future__ import annotations

import numpy as np
import pytest

from airdropsim.models._generated import multibody_eom, rigid_eom
from tests.reference.newton_euler import (
    multibody_accelerations,
    random_multibody_coords,
    random_multibody_loads,
    random_multibody_params,
    random_rigid_loads,
    random_rigid_params,
    random_speeds,
    rigid_accelerations,
)

N_STATES = 100
RTOL = 1e-9


def _kane_multibody(coords, speeds, params, loads):
    n = multibody_eom.N_SPEEDS
    mass, forcing = np.zeros((n, n)), np.zeros(n)
    p = np.array([params[k] for k in multibody_eom.PARAMS])
    ld = np.array([loads[k] for k in multibody_eom.LOADS])
    multibody_eom.mass_forcing(coords, speeds, p, ld, mass, forcing)
    return np.linalg.solve(mass, forcing)


def _kane_rigid(speeds, params, loads):
    n = rigid_eom.N_SPEEDS
    mass, forcing = np.zeros((n, n)), np.zeros(n)
    p = np.array([params[k] for k in rigid_eom.PARAMS])
    ld = np.array([loads[k] for k in rigid_eom.LOADS])
    rigid_eom.mass_forcing(np.zeros(1), speeds, p, ld, mass, forcing)
    return np.linalg.solve(mass, forcing)


def _rel_err(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


def test_multibody_matches_newton_euler():
    rng = np.random.default_rng(20260301)
    errors = []
    for _ in range(N_STATES):
        coords = random_multibody_coords(rng)
        speeds = random_speeds(rng, multibody_eom.N_SPEEDS)
        params = random_multibody_params(rng)
        loads = random_multibody_loads(rng)
        kane = _kane_multibody(coords, speeds, params, loads)
        ref = multibody_accelerations(coords, speeds, params, loads)
        errors.append(_rel_err(kane, ref))
    worst = max(errors)
    assert worst < RTOL, f"worst relative difference {worst:.3e} over {N_STATES} states"


def test_rigid_matches_newton_euler():
    rng = np.random.default_rng(20260302)
    errors = []
    for _ in range(N_STATES):
        speeds = random_speeds(rng, rigid_eom.N_SPEEDS)
        params = random_rigid_params(rng)
        loads = random_rigid_loads(rng)
        kane = _kane_rigid(speeds, params, loads)
        ref = rigid_accelerations(speeds, params, loads)
        errors.append(_rel_err(kane, ref))
    worst = max(errors)
    assert worst < RTOL, f"worst relative difference {worst:.3e} over {N_STATES} states"


@pytest.mark.parametrize(
    ("index", "load"),
    list(
        enumerate(
            [
                "g_x",
                "g_y",
                "g_z",
                "f_uav_x",
                "f_uav_y",
                "f_uav_z",
                "t_uav_x",
                "t_uav_y",
                "t_uav_z",
                "t_bearing",
                "f_chute_x",
                "f_chute_y",
                "f_chute_z",
                "t_chute_x",
                "t_chute_y",
                "t_chute_z",
            ]
        )
    ),
)
def test_multibody_each_load_alone(index, load):
    """One load at a time, zero speeds: each input's point, frame and sign is right.

    With all speeds zero the response is linear in the load, so an error in a single
    input cannot hide behind the others.
    """
    rng = np.random.default_rng(20260400 + index)
    for _ in range(5):
        coords = random_multibody_coords(rng)
        speeds = np.zeros(multibody_eom.N_SPEEDS)
        params = random_multibody_params(rng)
        loads = dict.fromkeys(multibody_eom.LOADS, 0.0)
        loads[load] = rng.uniform(1.0, 10.0)
        kane = _kane_multibody(coords, speeds, params, loads)
        ref = multibody_accelerations(coords, speeds, params, loads)
        assert np.linalg.norm(ref) > 0
        assert _rel_err(kane, ref) < RTOL
