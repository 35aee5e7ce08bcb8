"""The whole user flow: mission up, GUIDED, armed, started, items reached, station kept."""

import math

import fgcs

mav = fgcs.mav
GOAL_NE = (50.0, 50.0)  # model (0.5, 0.5) at L = 100 m
# `flowguide simulate --start 0.6,0.5` (T_H = 4, R/Q = 2) orbits the goal out to 12.0 m.
STATION_RADIUS_M = 15.0


def test_mission_to_the_loiter_and_station_keeping(gcs):
    specs = [{"command": "waypoint", "model": [0.5, 0.5], "radius_m": 3.0},
             {"command": "loiter_unlim", "model": [0.5, 0.5]}]
    assert fgcs.upload(gcs, [fgcs.item_wire(i, s, 100.0) for i, s in enumerate(specs)]) \
        == mav.MAV_MISSION_ACCEPTED
    fgcs.set_guided_and_arm(gcs)
    assert fgcs.command_long(gcs, fgcs.GUIDANCE, mav.MAV_CMD_MISSION_START) == mav.MAV_RESULT_ACCEPTED
    reached = []
    while len(reached) < 2:
        reached.append(fgcs.wait(gcs, "MISSION_ITEM_REACHED", fgcs.from_guidance, timeout=60).seq)
    assert reached == [0, 1]
    cur = fgcs.wait(gcs, "MISSION_CURRENT", fgcs.from_guidance)
    assert cur.seq == 1
    # Setpoints are flowing and the vehicle keeps station for 400 s of vehicle time.
    sp = fgcs.wait(gcs, "POSITION_TARGET_LOCAL_NED", lambda p: p.get_srcComponent() == 1)
    assert math.hypot(sp.vx, sp.vy) > 0
    first = fgcs.position(gcs)
    dist = []
    while True:
        p = fgcs.position(gcs)
        dist.append(math.hypot(p.x - GOAL_NE[0], p.y - GOAL_NE[1]))
        if p.time_boot_ms - first.time_boot_ms >= 400_000:
            break
    assert max(dist) < STATION_RADIUS_M, max(dist)
    for name in ["MPC_MS", "MPC_J", "GOAL_DIST"]:
        v = fgcs.named(gcs, name, timeout=10)
        assert v.get_srcComponent() == fgcs.GUIDANCE and math.isfinite(v.value)


def test_reposition_sets_a_station_at_once_and_refuses_outside(gcs):
    fgcs.set_guided_and_arm(gcs)
    origin_lat, origin_lon = -35.363261, 149.165230
    lat = origin_lat + math.degrees(50.0 / 6371000.0)
    lon = origin_lon + math.degrees(60.0 / (6371000.0 * math.cos(math.radians(origin_lat))))
    gcs.mav.command_int_send(1, fgcs.GUIDANCE, mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_DO_REPOSITION, 0, 0,
                             -1, 0, 0, float("nan"), round(lat * 1e7), round(lon * 1e7), 0.0)
    ack = fgcs.wait(gcs, "COMMAND_ACK", lambda a: a.command == mav.MAV_CMD_DO_REPOSITION)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    d = fgcs.named(gcs, "GOAL_DIST", timeout=10)
    assert d.value < 15.0  # starts 10 m from (0.6, 0.5)
    gcs.mav.command_int_send(1, fgcs.GUIDANCE, mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_DO_REPOSITION, 0, 0,
                             -1, 0, 0, float("nan"), round((origin_lat + 0.01) * 1e7),
                             round(lon * 1e7), 0.0)
    ack = fgcs.wait(gcs, "COMMAND_ACK", lambda a: a.command == mav.MAV_CMD_DO_REPOSITION)
    assert ack.result == mav.MAV_RESULT_DENIED


def test_start_without_a_mission_is_denied(gcs):
    assert fgcs.command_long(gcs, fgcs.GUIDANCE, mav.MAV_CMD_MISSION_START) == mav.MAV_RESULT_DENIED
