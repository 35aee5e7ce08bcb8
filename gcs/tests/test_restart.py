"""Mission and parameters survive a guidance restart."""

import fgcs

mav = fgcs.mav


def test_params_and_mission_survive_a_restart(sitl, gcs):
    assert fgcs.param_set(gcs, "MPC_HORIZON", 6.0)[0] == 6.0
    wire = fgcs.item_wire(0, {"command": "loiter_unlim", "model": [1.5, 0.5]}, 100.0)
    assert fgcs.upload(gcs, [wire]) == mav.MAV_MISSION_ACCEPTED
    sitl.stop_guidance()
    sitl.start_guidance()
    fgcs.wait(gcs, "HEARTBEAT", fgcs.from_guidance, timeout=10)
    assert fgcs.param_get(gcs, "MPC_HORIZON") == 6.0
    down = fgcs.download(gcs)
    assert [(i.command, i.x, i.y) for i in down] == [(wire[1], wire[4], wire[5])]
