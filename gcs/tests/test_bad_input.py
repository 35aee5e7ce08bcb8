"""Malformed frames are dropped and counted; NaN setpoints are ignored; nothing crashes."""

import math

import fgcs

mav = fgcs.mav


def test_garbage_truncated_and_corrupt_frames_are_counted(gcs, sitl):
    before = fgcs.wait(gcs, "SYS_STATUS", timeout=5).errors_comm
    good = gcs.mav.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(gcs.mav)
    corrupt = bytearray(good)
    corrupt[-3] ^= 0xFF
    for junk in [b"\x00\x01\x02 not mavlink", good[:-4], bytes(corrupt)]:
        gcs.write(junk)
    after = fgcs.wait(gcs, "SYS_STATUS", lambda s: s.errors_comm >= before + 3, timeout=10).errors_comm
    assert after >= before + 3
    # Still answering.
    assert fgcs.command_long(gcs, 1, mav.MAV_CMD_REQUEST_MESSAGE,
                             mav.MAVLINK_MSG_ID_SYSTEM_TIME) == mav.MAV_RESULT_ACCEPTED
    assert sitl.vehicle.poll() is None and sitl.guidance.poll() is None


def send_velocity(gcs, vn, ve):
    gcs.mav.set_position_target_local_ned_send(0, 1, 1, mav.MAV_FRAME_LOCAL_NED, 0x0DC7, 0, 0, 0,
                                               vn, ve, 0, 0, 0, 0, 0, 0)


def test_nan_setpoints_are_ignored_and_valid_ones_clamped(gcs):
    fgcs.set_guided_and_arm(gcs)  # no mission: the guidance stays idle, the GCS drives
    send_velocity(gcs, 0.05, 5.0)  # 5 m/s east: clamps to 0.125 m/s
    sp = fgcs.wait(gcs, "POSITION_TARGET_LOCAL_NED",
                   lambda p: p.get_srcComponent() == 1 and p.vy > 0, timeout=5)
    assert abs(sp.vy - 0.125) < 1e-6 and abs(sp.vx - 0.05) < 1e-6
    send_velocity(gcs, float("nan"), 0.0)
    for _ in range(3):
        sp = fgcs.wait(gcs, "POSITION_TARGET_LOCAL_NED", lambda p: p.get_srcComponent() == 1)
        assert math.isfinite(sp.vx) and math.isfinite(sp.vy)
    p = fgcs.position(gcs)
    assert math.isfinite(p.x) and math.isfinite(p.y)


def test_setpoint_timeout_stops_the_thrust_and_says_so(gcs):
    fgcs.set_guided_and_arm(gcs)
    send_velocity(gcs, 0.05, 0.05)
    text = fgcs.wait(gcs, "STATUSTEXT", lambda s: "timeout" in s.text, timeout=10)
    assert text.get_srcComponent() == 1
    sp = fgcs.wait(gcs, "POSITION_TARGET_LOCAL_NED", lambda p: p.get_srcComponent() == 1)
    assert sp.vx == 0 and sp.vy == 0
