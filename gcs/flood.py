"""A stranger on a vehicle link: floods it with what a vehicle with signing must refuse, and
counts what it sent.

Each round sends, as system 66 (or --sysid), to components 0, 1 and 191 of system 1:
unsigned state-changing messages (commands: mode, arm, disarm, mission start, RTL, speed,
mission current, home, reposition; SET_MODE; MISSION_COUNT, MISSION_CLEAR_ALL,
MISSION_SET_CURRENT; PARAM_SET; position and velocity targets), the same messages signed
with a wrong key, a LOCAL_POSITION_NED forged as the vehicle (1, 1), then one corrupted frame
(a valid frame with a payload byte flipped: bad CRC) and one datagram of random garbage (no
MAVLink start byte in it, so it never frames as a message).

Starts after --after seconds, runs until SIGTERM / SIGINT (or --seconds), then prints its
counts as one JSON line:
{"unsigned": N, "wrong_key": N, "corrupted": N, "garbage": N}.

    .venv-gcs/bin/python gcs/flood.py --connect udpout:127.0.0.1:14600 --rate 400
"""

import argparse
import json
import os
import random
import signal
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

mav = mavutil.mavlink
COMPONENTS = (0, 1, 191)
WRONG_KEY = bytes(range(100, 132))
# Bytes that never start a frame (0xFE: MAVLink 1, 0xFD: MAVLink 2).
NOISE = [b for b in range(256) if b not in (0xFD, 0xFE)]


def messages(m, comp):
    """The state-changing messages a stranger would send to (1, comp)."""
    cl = lambda cmd, *p: m.command_long_encode(1, comp, cmd, 0, *(list(p) + [0] * (7 - len(p))))  # noqa: E731
    return [
        cl(mav.MAV_CMD_DO_SET_MODE, 1, 4),
        cl(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0),
        cl(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1),
        cl(mav.MAV_CMD_MISSION_START),
        cl(mav.MAV_CMD_NAV_RETURN_TO_LAUNCH),
        cl(mav.MAV_CMD_DO_CHANGE_SPEED, 1, 0.01),
        cl(mav.MAV_CMD_DO_SET_MISSION_CURRENT, 0),
        cl(mav.MAV_CMD_DO_SET_HOME, 1),
        m.command_int_encode(1, comp, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                             mav.MAV_CMD_DO_REPOSITION, 0, 0, -1, 1, 0, 0,
                             -353632610, 1491652300, 0),
        m.set_mode_encode(1, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4),
        m.mission_count_encode(1, comp, 1, 0),
        m.mission_clear_all_encode(1, comp, 0),
        m.mission_set_current_encode(1, comp, 0),
        m.param_set_encode(1, comp, b"WP_SPEED", 0.01, mav.MAV_PARAM_TYPE_REAL32),
        m.set_position_target_local_ned_encode(0, 1, comp, mav.MAV_FRAME_LOCAL_NED, 0x0DC7,
                                               0, 0, 0, 1.0, 1.0, 0, 0, 0, 0, 0, 0),
        m.set_position_target_global_int_encode(0, 1, comp, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                                0x0DF8, -353632610, 1491652300, 0,
                                                0, 0, 0, 0, 0, 0, 0, 0),
    ]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--connect", required=True, help="the vehicle link, e.g. udpout:HOST:PORT")
    ap.add_argument("--sysid", type=int, default=66)
    ap.add_argument("--rate", type=float, default=400.0, help="frames per second (about)")
    ap.add_argument("--after", type=float, default=0.0, help="wait this long before the flood")
    ap.add_argument("--seconds", type=float, default=None, help="stop after this long")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    conn = mavutil.mavlink_connection(a.connect, source_system=a.sysid, source_component=190)
    plain = mav.MAVLink(None, srcSystem=a.sysid, srcComponent=190)
    wrong = mav.MAVLink(None, srcSystem=a.sysid, srcComponent=190)
    wrong.signing.secret_key = WRONG_KEY
    wrong.signing.link_id = 7
    wrong.signing.sign_outgoing = True
    wrong.signing.timestamp = int((time.time() - 1420070400) * 100000)
    forger = mav.MAVLink(None, srcSystem=1, srcComponent=1)
    counts = {"unsigned": 0, "wrong_key": 0, "corrupted": 0, "garbage": 0}
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    time.sleep(a.after)
    t0 = time.monotonic()
    sent = 0

    def out(buf, kind):
        nonlocal sent
        conn.write(bytes(buf))
        counts[kind] += 1
        sent += 1
        # Pace to the rate (a flood, not a lost-datagram race on the host's buffers).
        ahead = sent / a.rate - (time.monotonic() - t0)
        if ahead > 0:
            time.sleep(ahead)

    while not stop and (a.seconds is None or time.monotonic() - t0 < a.seconds):
        for comp in COMPONENTS:
            for msg in messages(plain, comp):
                out(msg.pack(plain), "unsigned")
            for msg in messages(wrong, comp):
                out(msg.pack(wrong), "wrong_key")
        pos = forger.local_position_ned_encode(0, 0, 0, 0, 0, 0, 0)
        out(pos.pack(forger), "unsigned")
        bad = bytearray(plain.heartbeat_encode(6, 8, 0, 0, 0).pack(plain))
        bad[12] ^= 0x55
        out(bad, "corrupted")
        noise = bytes(rng.choice(NOISE) for _ in range(rng.randrange(1, 280)))
        out(noise, "garbage")
        if stop:
            break
    print(json.dumps(counts), flush=True)


if __name__ == "__main__":
    main()
