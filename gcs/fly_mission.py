#!/usr/bin/env python3
"""Fly a mission with flowguide: upload, GUIDED, arm, start, watch to the loiter, summarize.

  fly_mission.py [--connect URL] [--key-file FILE] MISSION.toml [--watch S]
  fly_mission.py [--connect URL] [--key-file FILE] --point X Y [--point X Y ...] [--watch S]

A mission file is the TOML of config/missions/ (`[[item]]` with command = waypoint |
loiter_time | loiter_unlim and model = [x, y] / ned_m = [n, e] / latlon = [lat, lon]).
`--point` gives model-frame waypoints on the command line; the last one becomes a
NAV_LOITER_UNLIM. After the vehicle reaches its first loiter item the script watches `--watch`
seconds of vehicle time (default 800 s, one gyre period at the default scales) and prints
the distance to the goal and the energy used. Exit 0 on success, 1 on failure.
"""

import argparse
import math
import sys

import fgcs

mav = fgcs.mav


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mission", nargs="?")
    fgcs.add_connect_args(ap)
    ap.add_argument("--point", nargs=2, type=float, action="append", metavar=("X", "Y"))
    ap.add_argument("--watch", type=float, default=800.0, help="vehicle seconds to watch the loiter")
    ap.add_argument("--timeout", type=float, default=300.0, help="wall seconds to reach the loiter")
    a = ap.parse_args(argv)
    if (a.mission is None) == (a.point is None):
        ap.error("give a mission file or --point, not both")
    if a.mission:
        _, specs = fgcs.load_mission(a.mission)
    else:
        specs = [{"command": "waypoint", "model": p} for p in a.point]
        specs.append({"command": "loiter_unlim", "model": a.point[-1]})
    m = fgcs.connect(a.connect, key_file=a.key_file)
    length = fgcs.param_get(m, "FG_LEN_SCALE")
    wires = [fgcs.item_wire(i, s, length) for i, s in enumerate(specs)]
    result = fgcs.upload(m, wires)
    if result != mav.MAV_MISSION_ACCEPTED:
        print(f"mission refused: {mav.enums['MAV_MISSION_RESULT'][result].name}", file=sys.stderr)
        return 1
    print(f"uploaded {len(wires)} items")
    fgcs.set_guided_and_arm(m)
    print(f"vehicle: {m.flightmode}, armed")
    if fgcs.command_long(m, fgcs.GUIDANCE, mav.MAV_CMD_MISSION_START) != mav.MAV_RESULT_ACCEPTED:
        print("MISSION_START refused", file=sys.stderr)
        return 1
    loiter = next(i for i, s in enumerate(specs) if s["command"].startswith("loiter"))
    goal = wires[loiter]
    tau = 0.0
    while True:
        msg = fgcs.wait(m, ["MISSION_ITEM_REACHED", "LOCAL_POSITION_NED"],
                        timeout=a.timeout, what="the loiter item")
        if msg.get_type() == "LOCAL_POSITION_NED":
            tau = msg.time_boot_ms / 1000
        else:
            print(f"reached item {msg.seq} at vehicle time {tau:.1f} s")
            if msg.seq == loiter:
                break
    gn, ge = goal[4] * 1e-4, goal[5] * 1e-4
    if goal[0] != mav.MAV_FRAME_LOCAL_NED:
        origin = fgcs.wait(m, "GPS_GLOBAL_ORIGIN", timeout=10)
        r = 6371000.0
        lat0 = math.radians(origin.latitude * 1e-7)
        gn = math.radians(goal[4] * 1e-7 - origin.latitude * 1e-7) * r
        ge = math.radians(goal[5] * 1e-7 - origin.longitude * 1e-7) * r * math.cos(lat0)
    track, e0, e1 = fgcs.watch(m, a.watch)
    dists = [math.hypot(n - gn, e - ge) for _, n, e in track]
    print(f"station-keeping over {a.watch:.0f} s: distance to goal mean {sum(dists) / len(dists):.2f} m, "
          f"max {max(dists):.2f} m; energy {e1 - e0:.6f} (model units), "
          f"total {e1:.6f}")
    return 0


if __name__ == "__main__":
    fgcs.script(main)
