"""A ground station sees the vehicle as an ArduPilot Rover boat and drives its modes and arming."""

import fgcs

mav = fgcs.mav


def test_heartbeat_names_the_vehicle_and_its_mode(gcs):
    hb = fgcs.wait(gcs, "HEARTBEAT", lambda h: h.get_srcComponent() == 1)
    assert hb.type == mav.MAV_TYPE_SURFACE_BOAT
    assert hb.autopilot == mav.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert hb.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert gcs.flightmode == "MANUAL"
    assert not gcs.motors_armed()
    g = fgcs.wait(gcs, "HEARTBEAT", fgcs.from_guidance)
    assert g.type == mav.MAV_TYPE_ONBOARD_CONTROLLER


def test_guided_and_armed_then_hold_and_disarmed(gcs):
    fgcs.set_guided_and_arm(gcs)
    assert gcs.flightmode == "GUIDED" and gcs.motors_armed()
    assert fgcs.command_long(gcs, 1, mav.MAV_CMD_DO_SET_MODE,
                             mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4) == mav.MAV_RESULT_ACCEPTED
    assert fgcs.command_long(gcs, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0) == mav.MAV_RESULT_ACCEPTED
    hb = fgcs.wait(gcs, "HEARTBEAT", lambda h: h.get_srcComponent() == 1 and h.custom_mode == 4)
    assert not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
    assert gcs.flightmode == "HOLD"


def test_unknown_mode_and_command_are_refused(gcs):
    assert fgcs.command_long(gcs, 1, mav.MAV_CMD_DO_SET_MODE,
                             mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 7) == mav.MAV_RESULT_DENIED
    assert fgcs.command_long(gcs, 1, mav.MAV_CMD_NAV_TAKEOFF) == mav.MAV_RESULT_UNSUPPORTED
    assert fgcs.command_long(gcs, fgcs.GUIDANCE, mav.MAV_CMD_NAV_TAKEOFF) == mav.MAV_RESULT_UNSUPPORTED


def test_telemetry_and_message_intervals(gcs):
    for t in ["SYS_STATUS", "SYSTEM_TIME", "GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"]:
        fgcs.wait(gcs, t, timeout=5)
    for name in ["ENERGY", "FLOW_N", "FLOW_E"]:
        fgcs.named(gcs, name)
    # One-shot request, then a stream turned off and on again.
    assert fgcs.command_long(gcs, 1, mav.MAV_CMD_REQUEST_MESSAGE,
                             mav.MAVLINK_MSG_ID_HOME_POSITION) == mav.MAV_RESULT_ACCEPTED
    fgcs.wait(gcs, "HOME_POSITION", timeout=5)
    assert fgcs.command_long(gcs, 1, mav.MAV_CMD_SET_MESSAGE_INTERVAL,
                             mav.MAVLINK_MSG_ID_SYSTEM_TIME, -1) == mav.MAV_RESULT_ACCEPTED
    gcs.recv_match(type="SYSTEM_TIME", blocking=True, timeout=0.2)  # one may be in flight
    assert gcs.recv_match(type="SYSTEM_TIME", blocking=True, timeout=0.5) is None
    assert fgcs.command_long(gcs, 1, mav.MAV_CMD_SET_MESSAGE_INTERVAL,
                             mav.MAVLINK_MSG_ID_SYSTEM_TIME, 0) == mav.MAV_RESULT_ACCEPTED
    fgcs.wait(gcs, "SYSTEM_TIME", timeout=5)
    assert fgcs.command_long(gcs, 1, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 9999, 1e6) == mav.MAV_RESULT_DENIED


def test_vehicle_parameters(gcs):
    gcs.mav.param_request_list_send(1, 1)
    got = {}
    while len(got) < 3:
        p = fgcs.wait(gcs, "PARAM_VALUE", lambda p: p.get_srcComponent() == 1)
        got[p.param_id] = p.param_value
    assert got["SIM_SPEEDUP"] == 100.0 and got["GUID_TIMEOUT"] == 3.0
    assert abs(got["SIM_UMAX_MS"] - 0.125) < 1e-6
    gcs.mav.param_set_send(1, 1, b"GUID_TIMEOUT", 5.0, mav.MAV_PARAM_TYPE_REAL32)
    p = fgcs.wait(gcs, "PARAM_VALUE", lambda p: p.get_srcComponent() == 1 and p.param_id == "GUID_TIMEOUT")
    assert p.param_value == 5.0
    gcs.mav.param_set_send(1, 1, b"SIM_SPEEDUP", 1.0, mav.MAV_PARAM_TYPE_REAL32)
    p = fgcs.wait(gcs, "PARAM_VALUE", lambda p: p.get_srcComponent() == 1 and p.param_id == "SIM_SPEEDUP")
    assert p.param_value == 100.0
