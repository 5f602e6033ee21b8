"""Compiled dispatch of the model registry: model id -> the model's function.

GENERATED from ``models/registry.py`` by ``python -m airdropsim.models.codegen``;
do not edit.
"""

# ruff: noqa
import numba

from airdropsim.models import flight, multibody, pack, pointmass, rigid

DESCENT_MODELS = ('multibody', 'rigid', 'pointmass', 'flight', 'pack')


@numba.njit(cache=True, nogil=True)
def rhs(model_id, t, y, p, env, dydt, work):
    """``rhs`` of model ``model_id`` (``DESCENT_MODELS`` order)."""
    if model_id == 0:
        multibody.rhs(t, y, p, env, dydt, work)
    elif model_id == 1:
        rigid.rhs(t, y, p, env, dydt, work)
    elif model_id == 2:
        pointmass.rhs(t, y, p, env, dydt, work)
    elif model_id == 3:
        flight.rhs(t, y, p, env, dydt, work)
    elif model_id == 4:
        pack.rhs(t, y, p, env, dydt, work)


@numba.njit(cache=True, nogil=True)
def uav_motion(model_id, y, p, dcm, r, v, w):
    """``uav_motion`` of model ``model_id`` (``DESCENT_MODELS`` order)."""
    if model_id == 0:
        multibody.uav_motion(y, p, dcm, r, v, w)
    elif model_id == 1:
        rigid.uav_motion(y, p, dcm, r, v, w)
    elif model_id == 2:
        pointmass.uav_motion(y, p, dcm, r, v, w)
    elif model_id == 3:
        flight.uav_motion(y, p, dcm, r, v, w)
    elif model_id == 4:
        pack.uav_motion(y, p, dcm, r, v, w)


@numba.njit(cache=True, nogil=True)
def uav_frame(model_id, y, p, q, vb):
    """``uav_frame`` of model ``model_id`` (``DESCENT_MODELS`` order)."""
    if model_id == 0:
        multibody.uav_frame(y, p, q, vb)
    elif model_id == 1:
        rigid.uav_frame(y, p, q, vb)
    elif model_id == 2:
        pointmass.uav_frame(y, p, q, vb)
    elif model_id == 3:
        flight.uav_frame(y, p, q, vb)
    elif model_id == 4:
        pack.uav_frame(y, p, q, vb)


@numba.njit(cache=True, nogil=True)
def uav_height(model_id, y, p, dcm):
    """``uav_height`` of model ``model_id`` (``DESCENT_MODELS`` order)."""
    if model_id == 0:
        return multibody.uav_height(y, p, dcm)
    elif model_id == 1:
        return rigid.uav_height(y, p, dcm)
    elif model_id == 2:
        return pointmass.uav_height(y, p, dcm)
    elif model_id == 3:
        return flight.uav_height(y, p, dcm)
    elif model_id == 4:
        return pack.uav_height(y, p, dcm)
    return 0.0


@numba.njit(cache=True, nogil=True)
def canopy_point(model_id, y, p, r, v, work):
    """``canopy_point`` of model ``model_id`` (``DESCENT_MODELS`` order)."""
    if model_id == 0:
        multibody.canopy_point(y, p, r, v, work)
    elif model_id == 1:
        rigid.canopy_point(y, p, r, v, work)
    elif model_id == 2:
        pointmass.canopy_point(y, p, r, v, work)
    elif model_id == 3:
        flight.canopy_point(y, p, r, v, work)
    elif model_id == 4:
        pack.canopy_point(y, p, r, v, work)


@numba.njit(cache=True, nogil=True)
def acceleration_from(model_id, y, p, dydt, a, work):
    """``acceleration_from`` of model ``model_id`` (``DESCENT_MODELS`` order)."""
    if model_id == 0:
        multibody.acceleration_from(y, p, dydt, a, work)
    elif model_id == 1:
        rigid.acceleration_from(y, p, dydt, a, work)
    elif model_id == 2:
        pointmass.acceleration_from(y, p, dydt, a, work)
    elif model_id == 3:
        flight.acceleration_from(y, p, dydt, a, work)
    elif model_id == 4:
        pack.acceleration_from(y, p, dydt, a, work)


@numba.njit(cache=True, nogil=True)
def riser_load(model_id, t, y, p, env, out, work):
    """``riser_load`` of model ``model_id`` (``DESCENT_MODELS`` order)."""
    if model_id == 0:
        multibody.riser_load(t, y, p, env, out, work)
    elif model_id == 1:
        rigid.riser_load(t, y, p, env, out, work)
    elif model_id == 2:
        pointmass.riser_load(t, y, p, env, out, work)
    elif model_id == 3:
        flight.riser_load(t, y, p, env, out, work)
    elif model_id == 4:
        pack.riser_load(t, y, p, env, out, work)


@numba.njit(cache=True, nogil=True)
def oscillators(model_id, t, y, p, env, osc, work):
    """``oscillators`` of model ``model_id`` (``DESCENT_MODELS`` order)."""
    if model_id == 0:
        return multibody.oscillators(t, y, p, env, osc, work)
    elif model_id == 1:
        return rigid.oscillators(t, y, p, env, osc, work)
    elif model_id == 2:
        return pointmass.oscillators(t, y, p, env, osc, work)
    elif model_id == 3:
        return flight.oscillators(t, y, p, env, osc, work)
    elif model_id == 4:
        return pack.oscillators(t, y, p, env, osc, work)
    return 0
