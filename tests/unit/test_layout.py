"""The parameter vector's first block is passed straight to the generated kernel."""

from airdropsim.models import layout as L
from airdropsim.models._generated import multibody_eom
from airdropsim.models.derive import MULTIBODY_PARAMS


def test_kernel_parameter_block_matches_the_derivation_order():
    names = []
    for name in L.PARAMS.names():
        start, length = L.PARAMS.blocks[name]
        if start >= L.N_KERNEL_PARAMS:
            break
        names += [name] if length == 1 else [f"{name}_{'xyz'[i]}" for i in range(length)]
    expected = [
        n.replace("i_uav_xx", "i_uav_x").replace("i_uav_yy", "i_uav_y") for n in MULTIBODY_PARAMS
    ]
    expected = [n.replace("i_uav_zz", "i_uav_z") for n in expected]
    assert names == expected
    assert tuple(MULTIBODY_PARAMS) == multibody_eom.PARAMS


def test_state_layout_is_contiguous_and_named():
    assert L.MULTIBODY_STATE_SIZE == 34
    assert L.S_SPEEDS + 10 == L.S_MODE_Q
    assert L.MULTIBODY_STATE.slice("omega_chute_rel") == slice(L.S_W_REL, L.S_W_REL + 3)
