"""The model registry: every model of the house, what it exports, and its compiled id.

A *model* is a module that exports, compiled with numba (``cache=True``):

``rhs(t, y, p, env, dydt, work)``
    the right-hand side ``dy/dt`` (``env``: the sample's
    :class:`~airdropsim.physics.environment.Environment`; ``work``: the scratch vector
    of ``models/work.py``, allocated once per sample by the caller, so that a call
    allocates nothing);
``uav_motion(y, p, dcm, r, v, w)``
    the UAV's own attitude (``dcm``: ground <- UAV body axes), mass-centre position
    and ground velocity (ground axes, m, m/s) and body rates (UAV axes, rad/s);
``uav_frame(y, p, q, vb)``
    the UAV's attitude quaternion (ground -> body, as integrated) and its mass-centre
    velocity in body axes (the model's own numbers: hand-offs copy them exactly);
``uav_height(y, p, dcm)``
    the UAV mass-centre height above ground, m (the ground event);
``canopy_point(y, p, r, v, work)``
    the canopy centre's ground position and velocity (NaN where the model has none);
``acceleration_from(y, p, dydt, a, work)``
    the UAV mass-centre acceleration in ground axes from the state derivative, m/s^2;
``riser_load(t, y, p, env, out, work)``
    the riser force on the chute, ground axes, N (zero where no riser carries a load);
``oscillators(t, y, p, env, osc, work)``
    the damped linear oscillators in its state (``models/oscillators.py``; 0 if none),
    which the compiled integrator propagates exactly (``integrate/lawson.py``);

and, in Python, its state layout, the width of its parameter vector, its initial state
from a scenario (descent models), the output columns that only it has, and the system
mass centre.  Nothing outside this module and the models themselves branches on a
model's name: the integrators call the generated compiled dispatch
(``dispatch.py``, written from :data:`MODELS` by ``python -m
airdropsim.models.codegen``) with the model's integer :attr:`ModelSpec.model_id`, and
Python code reads the :class:`ModelSpec`.

Adding a model: write its module with the exports above, add one :class:`ModelSpec` to
:data:`MODELS`, regenerate the dispatch.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from airdropsim.models import dispatch, flight, multibody, pack, pointmass, rigid
from airdropsim.models import layout as L
from airdropsim.models.uav_state import UavState
from airdropsim.models.work import new_work
from airdropsim.physics.layout import Layout

__all__ = [
    "COMPILED_EXPORTS",
    "DESCENT_MODELS",
    "MODELS",
    "MODEL_IDS",
    "ModelError",
    "ModelSpec",
    "get_model",
]

#: The compiled functions every model module exports (the generated dispatch's).
COMPILED_EXPORTS = (
    "rhs",
    "uav_motion",
    "uav_frame",
    "uav_height",
    "canopy_point",
    "acceleration_from",
    "riser_load",
    "oscillators",
)


class ModelError(ValueError):
    """Unknown model name."""


@dataclass(frozen=True)
class ModelSpec:
    """One model of the registry.

    Attributes
    ----------
    name : str
        The model's name (``--model``, result files).
    module : module
        The module holding its compiled exports (:data:`COMPILED_EXPORTS`).
    state : Layout
        The named layout of its state vector.
    n_params : int
        Width of its parameter vector (``layout.N_PARAMS`` or the flight model's).
    rotates : bool
        Whether the UAV has an attitude and body rates of its own (False: a point whose
        attitude is that of its velocity; its angular-rate column is the turn rate of
        the velocity).
    gravity_index : int
        Index of the gravitational acceleration in its parameter vector.
    description : str
        One line for docs and help.
    initial : callable or None
        ``(scenario, p, env) -> y`` at ejection (the descent models; see
        :meth:`initial_state`).
    from_uav : callable or None
        ``(uav_state, chute_axis, omega_chute, p, **kw) -> y``: the model's state from the
        UAV's (:class:`~airdropsim.models.uav_state.UavState`) and the chute's direction
        (ground axes, from the canopy toward the payload) and rate (rad/s, ground axes).
    fall_model : str
        The model the folded UAV falls as after this descent model (``folded_fall``).
    equilibrium : callable or None
        ``(y, p, env, t) -> None``: settle the model's internal (modal) states in place
        at their static equilibrium under the load of ``y`` at time ``t`` (the multibody
        canopy modes).
    extra_columns : callable or None
        ``(y) -> {name: column}``: output columns of this model only.
    mass_centre : callable or None
        ``(y, p) -> (n, 3)`` system mass centre, ground frame, m.
    reads_air_acceleration : callable or None
        ``(p) -> bool``: whether the right-hand side reads the air's acceleration with
        any of the parameter vectors ``p`` ((w,) or (n, w)): the canopy's apparent-mass
        reaction, ``+m_a Dw/Dt``.  That acceleration has a kink at every sample of the
        turbulence table and at the discrete gust's start and end, so the compiled
        engine ends its steps there
        (``segment.StopRule.knots``); None: the model reads the air's velocity only,
        which is smooth (C1) across them.
    """

    name: str
    module: ModuleType
    state: Layout
    n_params: int
    rotates: bool
    gravity_index: int
    description: str
    initial: Callable | None = None
    extra_columns: Callable | None = None
    mass_centre: Callable | None = None
    from_uav: Callable | None = None
    equilibrium: Callable | None = None
    fall_model: str = "rigid"
    reads_air_acceleration: Callable | None = None

    @property
    def state_size(self) -> int:
        return self.state.size

    @property
    def model_id(self) -> int:
        """Integer id of the compiled dispatch (its index in :data:`MODELS`)."""
        return list(MODELS).index(self.name)

    @property
    def rhs(self):
        return self.module.rhs

    def initial_state(self, scenario, p: np.ndarray, env=None) -> np.ndarray:
        """The state at ejection (``env``: the scenario's air; default its own)."""
        if self.initial is None:
            raise ValueError(f"the {self.name} model does not start at ejection")
        if env is None:
            from airdropsim.models.air import environment

            env = environment(scenario, 0.0)
        return self.initial(scenario, p, env)

    def positions(self, y: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
        """Ground positions of the bodies (``uav``, ``chute``, ``cm``; the UAV's DCMs
        ``dcm_uav``) for states ``y`` (n, m): the descent models' ``positions``."""
        return self.module.positions(y, p)

    def uav_state(self, y: np.ndarray, p: np.ndarray) -> UavState:
        """The UAV's own state in this model's state ``y`` (parameters ``p``)."""
        y = np.ascontiguousarray(y, dtype=float)
        p = np.ascontiguousarray(p, dtype=float)
        dcm = np.empty((3, 3))
        r = np.empty(3)
        v = np.empty(3)
        w = np.empty(3)
        q = np.empty(4)
        vb = np.empty(3)
        dispatch.uav_motion(self.model_id, y, p, dcm, r, v, w)
        dispatch.uav_frame(self.model_id, y, p, q, vb)
        return UavState(r, q, v, w, vb)

    def canopy_state(self, y: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Ground position and velocity of the canopy centre in the state ``y``, m, m/s."""
        r = np.empty(3)
        v = np.empty(3)
        y = np.ascontiguousarray(y, dtype=float)
        dispatch.canopy_point(self.model_id, y, np.ascontiguousarray(p), r, v, new_work())
        return r, v


def _cm(module: ModuleType) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    def mass_centre(y: np.ndarray, p: np.ndarray) -> np.ndarray:
        return module.positions(y, p)["cm"]

    return mass_centre


def _canopy_apparent_mass(p: np.ndarray) -> bool:
    """Whether any of the parameter vectors ``p`` has the canopy's apparent mass on
    (``P_CH_APPARENT``): the descent models then read the air's acceleration (the
    folded UAV alone, ``handoffs.uav_only_params``, has it off)."""
    return bool(np.any(np.atleast_2d(p)[:, L.P_CH_APPARENT] > 0.5))


#: Every model, in the order of the compiled ids.
MODELS: dict[str, ModelSpec] = {
    spec.name: spec
    for spec in (
        ModelSpec(
            "multibody",
            multibody,
            L.MULTIBODY_STATE,
            L.N_PARAMS,
            True,
            L.P_GRAVITY,
            "the 10-DOF Kane model: UAV 6-DOF, swivel 1-DOF, chute 3-DOF, six canopy modes",
            multibody.initial_state,
            multibody.extra_columns,
            _cm(multibody),
            multibody.state_from_uav,
            multibody.modal_equilibrium,
            reads_air_acceleration=_canopy_apparent_mass,
        ),
        ModelSpec(
            "rigid",
            rigid,
            L.RIGID_STATE,
            L.N_PARAMS,
            True,
            L.P_GRAVITY,
            "the paper's rigid-body model (RBD): UAV, swivel and chute locked in line",
            rigid.initial_state,
            None,
            _cm(rigid),
            rigid.state_from_uav,
            reads_air_acceleration=_canopy_apparent_mass,
        ),
        ModelSpec(
            "pointmass",
            pointmass,
            L.POINTMASS_STATE,
            L.N_PARAMS,
            False,
            L.P_GRAVITY,
            "a point mass on the system's drag (what open tools do under canopy)",
            pointmass.initial_state,
            None,
            _cm(pointmass),
            pointmass.state_from_uav,
            None,
            "pointmass",
            reads_air_acceleration=_canopy_apparent_mass,
        ),
        ModelSpec(
            "flight",
            flight,
            flight.FLIGHT_STATE,
            flight.N_FLIGHT_PARAMS,
            True,
            flight.FP_GRAVITY,
            "the UAV alone after the cut: unfolding wings, propeller, pull-up law",
        ),
        ModelSpec(
            "pack",
            pack,
            L.PACK_STATE,
            L.N_PARAMS,
            True,
            L.P_GRAVITY,
            "line stretch: the free UAV and the packed canopy trailing on its drag",
        ),
    )
}

#: The models that fly the descent under the canopy (``--model``).
DESCENT_MODELS = ("multibody", "rigid", "pointmass")

#: Compiled id of each model.
MODEL_IDS = {name: i for i, name in enumerate(MODELS)}


def get_model(name: str, *, descent: bool = True) -> ModelSpec:
    """The model called ``name`` (``descent``: one of :data:`DESCENT_MODELS`)."""
    choices = DESCENT_MODELS if descent else tuple(MODELS)
    if name not in choices:
        raise ModelError(f"--model: unknown model {name!r}; choose one of {choices}")
    return MODELS[name]
