"""Mission and parameters survive a guidance restart, even a SIGKILL mid-mission; a
restarted vehicle is re-synchronised."""

import json
import math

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


# Wall seconds for a restarted guidance to answer, asked once a second (a busy host).
RESTART_TIMEOUT_S = 10.0


def test_a_killed_guidance_resumes_the_mission_from_its_current_item(sitl, gcs):
    """SIGKILL mid-mission (no chance to save anything then): the restarted guidance comes back
    with the persisted parameters and mission, at the item it was flying, and flies on."""
    assert fgcs.param_set(gcs, "MPC_R_OVER_Q", 3.0)[0] == 3.0
    specs = [{"command": "waypoint", "model": [0.5, 0.5], "radius_m": 3.0},
             {"command": "waypoint", "model": [0.45, 0.55], "radius_m": 8.0},
             {"command": "loiter_unlim", "model": [0.5, 0.5]}]
    assert fgcs.upload(gcs, [fgcs.item_wire(i, s, 100.0) for i, s in enumerate(specs)]) \
        == mav.MAV_MISSION_ACCEPTED
    fgcs.set_guided_and_arm(gcs)
    assert fgcs.command_long(gcs, fgcs.GUIDANCE, mav.MAV_CMD_MISSION_START) == mav.MAV_RESULT_ACCEPTED
    # Past item 0, a state that lasts: item 1 can be reached at the very next report (its
    # circle overlaps item 0's), and the mission then stays at the unlimited loiter.
    # MISSION_CURRENT repeats every second, so a lost datagram does not lose the news.
    fgcs.wait(gcs, "MISSION_CURRENT", lambda c: fgcs.from_guidance(c) and c.seq >= 1, timeout=60)
    sitl.guidance.kill()
    sitl.guidance.wait(timeout=10)
    # The item it was flying when killed is the one it saved: a report read here can be older
    # than the guidance's last step. It saves before it reports, so it is past item 0.
    flying = json.loads((sitl.state_dir / "mission.json").read_text())["current"]
    assert flying >= 1
    sitl.start_guidance()
    # Asked until the restarted guidance answers (the killed one cannot): the vehicle forwards
    # component 191's frames in order, so every later one comes from the new process.
    assert fgcs.param_get(gcs, "MPC_R_OVER_Q", timeout=RESTART_TIMEOUT_S,
                          tries=int(RESTART_TIMEOUT_S)) == 3.0
    # It plans again (its solve-time report) and flies on to the last item.
    fgcs.named(gcs, "MPC_MS", timeout=10)
    fgcs.wait(gcs, "MISSION_CURRENT", lambda c: fgcs.from_guidance(c) and c.seq == 2, timeout=60)
    # Its first word on the mission is about the item it was flying: MISSION_CURRENT for it, or
    # MISSION_ITEM_REACHED for it if the vehicle was already there at the first position report
    # (never item 0 again). Read from its own .tlog, which the restart began anew.
    sitl.stop_guidance()
    reports = fgcs.tlog_sent(sitl.tmp / "guidance.tlog", ["MISSION_CURRENT", "MISSION_ITEM_REACHED"])
    assert reports and reports[0].seq == flying, (flying, [(r.get_type(), r.seq) for r in reports[:3]])


# Vehicle time the old boot runs before it is killed (ms).
OLD_BOOT_MS = 800_000


def test_a_restarted_vehicle_is_resynchronised(sitl, gcs):
    """The vehicle process dies and a new one boots on the same ports: its clock starts again,
    the guidance says it re-synchronised, and once re-armed in GUIDED it steers again."""
    wire = fgcs.item_wire(0, {"command": "loiter_unlim", "model": [0.5, 0.5]}, 100.0)
    assert fgcs.upload(gcs, [wire]) == mav.MAV_MISSION_ACCEPTED
    fgcs.set_guided_and_arm(gcs)
    assert fgcs.command_long(gcs, fgcs.GUIDANCE, mav.MAV_CMD_MISSION_START) == mav.MAV_RESULT_ACCEPTED
    fgcs.named(gcs, "MPC_MS", timeout=10)
    # Let the old boot's clock run well past what the new boot's will show when the guidance
    # first hears it (up to a heartbeat period and a process start, about 200 s of vehicle
    # time at speedup 100): only a clock that went back is a reboot to the guidance.
    before = fgcs.wait(gcs, "LOCAL_POSITION_NED", lambda p: p.time_boot_ms > OLD_BOOT_MS,
                       timeout=30, what="the old boot's clock past the margin")
    sitl.vehicle.kill()
    sitl.vehicle.wait(timeout=10)
    sitl.start_vehicle()
    after = fgcs.wait(gcs, "LOCAL_POSITION_NED", lambda p: p.time_boot_ms < before.time_boot_ms,
                      timeout=15, what="a position from the new boot")
    assert after.time_boot_ms < before.time_boot_ms
    fgcs.set_guided_and_arm(gcs)
    sp = fgcs.wait(gcs, "POSITION_TARGET_LOCAL_NED", lambda p: p.get_srcComponent() == 1
                   and math.hypot(p.vx, p.vy) > 0, timeout=15, what="setpoints on the new boot")
    assert sp.time_boot_ms >= after.time_boot_ms
    # Its STATUSTEXT is one datagram on the wire, so it is read from the guidance's own .tlog
    # (every frame it sent): the clock going back or the boot instant moving, whichever came first.
    sitl.stop_guidance()
    texts = fgcs.tlog_statustexts(sitl.tmp / "guidance.tlog")
    assert sum("re-synchronised" in t for t in texts) == 1, texts
