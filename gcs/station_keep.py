#!/usr/bin/env python3
"""Keep station with flowguide: DO_REPOSITION to a point, then watch the orbit.

  station_keep.py [--connect URL] [--key-file FILE] (--latlon LAT LON | --model X Y) [--periods K] [--arm]

Sends MAV_CMD_DO_REPOSITION (COMMAND_INT, global frame) to the guidance, which steers there at
once. With --arm it also sets GUIDED and arms. It then watches K gyre periods (default 2; a
period is --gyre-period model time units, default 10, times FG_TIME_SCALE seconds) and prints
the orbit: mean and max radius about the point, the orbit period (from the crossings of the
mean east position) and the actuation energy per gyre period. Exit 0 on success, 1 otherwise.
"""

import argparse
import math
import sys

import fgcs

mav = fgcs.mav
EARTH_RADIUS_M = 6371000.0


def orbit(track, goal):
    """(mean radius, max radius, period s or None) of [(t, north, east)] about goal (n, e)."""
    r = [math.hypot(n - goal[0], e - goal[1]) for _, n, e in track]
    mean_e = sum(e for _, _, e in track) / len(track)
    ups = [track[i][0] for i in range(1, len(track))
           if track[i - 1][2] < mean_e <= track[i][2]]
    period = (ups[-1] - ups[0]) / (len(ups) - 1) if len(ups) >= 2 else None
    return sum(r) / len(r), max(r), period


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    fgcs.add_connect_args(ap)
    where = ap.add_mutually_exclusive_group(required=True)
    where.add_argument("--latlon", nargs=2, type=float)
    where.add_argument("--model", nargs=2, type=float)
    ap.add_argument("--periods", type=float, default=2.0)
    ap.add_argument("--gyre-period", type=float, default=10.0, help="model time units")
    ap.add_argument("--arm", action="store_true", help="also set GUIDED and arm")
    a = ap.parse_args(argv)
    m = fgcs.connect(a.connect, key_file=a.key_file)
    length = fgcs.param_get(m, "FG_LEN_SCALE")
    tscale = fgcs.param_get(m, "FG_TIME_SCALE")
    m.mav.command_long_send(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, mav.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN,
                            0, 0, 0, 0, 0, 0)
    origin = fgcs.wait(m, "GPS_GLOBAL_ORIGIN", timeout=10)
    lat0, lon0 = origin.latitude * 1e-7, origin.longitude * 1e-7
    if a.model:
        north, east = a.model[1] * length, a.model[0] * length
        lat = lat0 + math.degrees(north / EARTH_RADIUS_M)
        lon = lon0 + math.degrees(east / (EARTH_RADIUS_M * math.cos(math.radians(lat0))))
    else:
        lat, lon = a.latlon
    north = math.radians(lat - lat0) * EARTH_RADIUS_M
    east = math.radians(lon - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0))
    if a.arm:
        fgcs.set_guided_and_arm(m)
    m.mav.command_int_send(1, fgcs.GUIDANCE, mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_DO_REPOSITION, 0, 0,
                           -1, 0, 0, float("nan"), round(lat * 1e7), round(lon * 1e7), 0.0)
    ack = fgcs.wait(m, "COMMAND_ACK", lambda k: k.command == mav.MAV_CMD_DO_REPOSITION
                    and fgcs.from_guidance(k), timeout=5)
    if ack.result != mav.MAV_RESULT_ACCEPTED:
        print(f"DO_REPOSITION refused ({ack.result})", file=sys.stderr)
        return 1
    print(f"station-keeping at {lat:.7f}, {lon:.7f} (north {north:.1f} m, east {east:.1f} m)")
    span = a.periods * a.gyre_period * tscale
    track, e0, e1 = fgcs.watch(m, span)
    mean_r, max_r, period = orbit(track, (north, east))
    per = (e1 - e0) / a.periods
    ptxt = f"{period:.0f} s" if period else "none seen"
    print(f"orbit over {a.periods:g} gyre periods: radius mean {mean_r:.2f} m, max {max_r:.2f} m; "
          f"period {ptxt}; energy per gyre period {per:.6f} (model units)")
    return 0


if __name__ == "__main__":
    fgcs.script(main)
