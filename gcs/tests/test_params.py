"""A ground station lists and sets the guidance's parameters; bad values are refused."""

import math

import fgcs

NAMES = {"MPC_HORIZON", "MPC_DT", "MPC_R_OVER_Q", "MPC_UMAX", "MPC_MODE", "FG_LEN_SCALE",
         "FG_TIME_SCALE"}
F32_TOL = 1e-6


def test_list_holds_the_mpc_and_frame_parameters(gcs):
    p = fgcs.params(gcs)
    assert NAMES <= set(p)
    assert p["MPC_HORIZON"] == 4.0 and p["FG_LEN_SCALE"] == 100.0 and p["FG_TIME_SCALE"] == 80.0


def test_set_then_read_back(gcs):
    value, refusal = fgcs.param_set(gcs, "MPC_R_OVER_Q", 3.5)
    assert value == 3.5 and refusal is None
    assert fgcs.param_get(gcs, "MPC_R_OVER_Q") == 3.5
    assert fgcs.param_set(gcs, "MPC_MODE", 1)[0] == 1


def test_bad_values_keep_the_old_one_and_say_why(gcs):
    for name, bad in [("MPC_HORIZON", -1.0), ("MPC_DT", float("nan")), ("MPC_MODE", 7),
                      ("FG_LEN_SCALE", 5.0)]:
        old = fgcs.param_get(gcs, name)
        value, refusal = fgcs.param_set(gcs, name, bad)
        assert math.isclose(value, old, rel_tol=F32_TOL), (name, value, old)
        assert refusal and name in refusal, (name, refusal)
