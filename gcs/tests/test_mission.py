"""Missions go up and come back down; bad items are answered with the right MISSION_ACK."""

import fgcs

mav = fgcs.mav


def wires():
    return [
        fgcs.item_wire(0, {"command": "waypoint", "model": [1.0, 0.5], "radius_m": 3.0}, 100.0),
        fgcs.item_wire(1, {"command": "loiter_time", "ned_m": [50.0, 150.0], "hold_s": 60.0}, 100.0),
        fgcs.item_wire(2, {"command": "loiter_unlim", "latlon": [-35.3628, 149.1660]}, 100.0),
    ]


def test_upload_then_download_returns_the_same_items(gcs):
    up = wires()
    assert fgcs.upload(gcs, up) == mav.MAV_MISSION_ACCEPTED
    down = fgcs.download(gcs)
    assert [(i.frame, i.command, i.param1, i.param2, i.x, i.y) for i in down] == \
        [(f, c, p1, p2, x, y) for f, c, p1, p2, x, y in up]


def test_clear_all(gcs):
    assert fgcs.upload(gcs, wires()) == mav.MAV_MISSION_ACCEPTED
    gcs.mav.mission_clear_all_send(1, fgcs.GUIDANCE, mav.MAV_MISSION_TYPE_MISSION)
    ack = fgcs.wait(gcs, "MISSION_ACK", fgcs.from_guidance)
    assert ack.type == mav.MAV_MISSION_ACCEPTED
    assert fgcs.download(gcs) == []


def test_bad_items(gcs):
    local = mav.MAV_FRAME_LOCAL_NED
    cases = [
        ((local, mav.MAV_CMD_NAV_LAND, 0, 0, 0, 0), mav.MAV_MISSION_UNSUPPORTED),
        # x is north: 150 m north of a 100 m tall domain.
        ((local, mav.MAV_CMD_NAV_WAYPOINT, 0, 0, 1_500_000, 500_000), mav.MAV_MISSION_INVALID_PARAM5_X),
        # y is east: 10 m west of the domain.
        ((local, mav.MAV_CMD_NAV_WAYPOINT, 0, 0, 500_000, -100_000), mav.MAV_MISSION_INVALID_PARAM6_Y),
        ((mav.MAV_FRAME_BODY_FRD, mav.MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0), mav.MAV_MISSION_UNSUPPORTED_FRAME),
    ]
    for item, want in cases:
        assert fgcs.upload(gcs, [item]) == want, item


def test_other_mission_types_are_unsupported(gcs):
    gcs.mav.mission_count_send(1, fgcs.GUIDANCE, 1, mav.MAV_MISSION_TYPE_FENCE)
    ack = fgcs.wait(gcs, "MISSION_ACK", fgcs.from_guidance)
    assert ack.type == mav.MAV_MISSION_UNSUPPORTED
