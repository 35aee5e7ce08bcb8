"""MAVProxy 1.8.75, typed at as an operator types (its stdin), against the vehicle and the
guidance: `wp load` of a waypoint file saved the ArduPilot way (item 0 = home), `wp list`,
`arm throttle`, `mode AUTO` until the mission is complete, `mode GUIDED` and `guided` to a
point, and `param set` on the guidance after `vehicle 1:191`. Unmodified: MAVProxy locks onto
the autopilot (component 1) itself; component 191 is chosen with its own `vehicle` command."""

import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from conftest import (CLIENT_SPEEDUP, GOTO_VEHICLE_S, START_EAST_M, START_NORTH_M, distance_m,
                      lat_lon)

# Installed into the test venv by scripts/test (gcs/requirements-mavproxy.txt).
MAVPROXY = Path(sys.executable).parent / "mavproxy.py"
# Every wait polls MAVProxy's output until a line shows the state; this is its generous overall
# limit, and RESEND_S how often a command is typed again while the state has not come.
TIMEOUT_S = 60.0
RESEND_S = 5.0
ARRIVED_M = 3.0  # WP_RADIUS (2 m) plus a position report's travel
# Vehicle time (GLOBAL_POSITION_INT.time_boot_ms) to be within ARRIVED_M of a point the boat has
# already reached (the end of an AUTO mission): a few position reports.
THERE_VEHICLE_S = 10.0
# Waits on the vehicle's clock get this much wall time per vehicle second as a hang guard: twice
# what CLIENT_SPEEDUP gives, for a host so busy that vehicle time slips.
HANG_PER_VEHICLE_S = 2.0 / CLIENT_SPEEDUP
MISSION_COMPLETE = 5  # MISSION_STATE_COMPLETE
LINE = r"(?:^|> )"  # a printed line's start: MAVProxy's prompt ("GUIDED> ") may come before it


class MavProxy:
    """mavproxy.py on a pipe: lines typed into its stdin, its stdout collected by a thread."""

    def __init__(self, url, log_path):
        self.lines = []
        self.cursor = 0  # the line after the last match
        self.lock = threading.Lock()
        self.log = open(log_path, "w")
        self.proc = subprocess.Popen(
            [str(MAVPROXY), f"--master={url}", "--no-state"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1,
            env={"PYTHONUNBUFFERED": "1", "PATH": str(MAVPROXY.parent) + ":/usr/bin:/bin",
                 "HOME": str(Path(log_path).parent)},
            cwd=Path(log_path).parent)
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self):
        for line in self.proc.stdout:
            with self.lock:
                self.lines.append(line.rstrip("\n"))
            self.log.write(line)
            self.log.flush()

    def type(self, command):
        self.log.write(f">>> {command}\n")
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def until(self, command, pattern, check=lambda m: True, resend=True):
        """Types `command` (again every RESEND_S if `resend`) until a line printed after it
        matches `pattern` and `check(match)` holds; returns the match. With no command, the
        lines looked at start after the last match (what MAVProxy printed once, in the same
        read as that match, is not skipped)."""
        with self.lock:
            start = self.cursor if command is None else len(self.lines)
        deadline = time.time() + TIMEOUT_S
        sent = 0.0
        while time.time() < deadline:
            if command and (sent == 0.0 or (resend and time.time() - sent > RESEND_S)):
                self.type(command)
                sent = time.time()
            with self.lock:
                new = self.lines[start:]
            for i, line in enumerate(new):
                m = re.search(pattern, line)
                if m and check(m):
                    self.cursor = start + i + 1
                    return m
            time.sleep(0.1)
        raise AssertionError(f"MAVProxy never printed /{pattern}/ after `{command}`; "
                             f"last lines: {self.lines[-15:]}")

    def close(self):
        self.proc.stdin.close()  # EOF stops MAVProxy
        try:
            self.proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.reader.join(timeout=5)
        self.log.close()


def write_waypoints(path, home, points):
    """A QGC WPL 110 file as MAVProxy and Mission Planner save it: line 0 is home (frame GLOBAL,
    altitude above mean sea level), then NAV_WAYPOINTs relative to home's altitude."""
    rows = [f"0\t1\t0\t16\t0\t0\t0\t0\t{home[0]:.8f}\t{home[1]:.8f}\t1.000000\t1"]
    rows += [f"{i}\t0\t3\t16\t0\t0\t0\t0\t{lat:.8f}\t{lon:.8f}\t0.000000\t1"
             for i, (lat, lon) in enumerate(points, start=1)]
    path.write_text("QGC WPL 110\n" + "\n".join(rows) + "\n")


def position(mp):
    """The vehicle's clock (s, time_boot_ms) and position (degrees) from its last
    GLOBAL_POSITION_INT."""
    m = mp.until("status GLOBAL_POSITION_INT",
                 r"GLOBAL_POSITION_INT \{time_boot_ms : (\d+), lat : (-?\d+), lon : (-?\d+)")
    return int(m.group(1)) / 1e3, (int(m.group(2)) / 1e7, int(m.group(3)) / 1e7)


def wait_near(mp, point, vehicle_s):
    """Polls the vehicle's position until it is within ARRIVED_M of `point`; fails when
    `vehicle_s` of vehicle time have passed without (the boat is not going there), or, as a hang
    guard, after HANG_PER_VEHICLE_S wall seconds per vehicle second (at least TIMEOUT_S)."""
    t0, _ = position(mp)
    hang = time.time() + max(vehicle_s * HANG_PER_VEHICLE_S, TIMEOUT_S)
    while True:
        t, at = position(mp)
        d = distance_m(*at, *point)
        if d < ARRIVED_M:
            return
        assert t - t0 <= vehicle_s, f"{d:.1f} m from {point} after {t - t0:.0f} s of vehicle time"
        assert time.time() < hang, f"vehicle time stalled at {t:.1f} s, {d:.1f} m from {point}"
        time.sleep(0.5)


@pytest.fixture
def mavproxy(client_sitl):
    mp = MavProxy(client_sitl.url, client_sitl.tmp / "mavproxy.log")
    yield mp
    mp.close()
    print("".join(f"mavproxy: {line}\n" for line in mp.lines))


def test_mavproxy_loads_a_waypoint_file_flies_it_in_auto_goes_guided_and_sets_a_guidance_parameter(
        client_sitl, mavproxy):
    mp = mavproxy
    mp.until(None, r"Detected vehicle 1:1 on link 0")
    mp.until(None, r"Received \d+ parameters")  # the vehicle's: MAVFTP refused, then the list

    home = lat_lon(START_EAST_M, START_NORTH_M)
    wps = [lat_lon(START_EAST_M + 8.0, START_NORTH_M), lat_lon(START_EAST_M + 8.0, START_NORTH_M + 8.0)]
    write_waypoints(client_sitl.tmp / "mission.txt", home, wps)
    mp.until("wp load mission.txt", r"Sent all 3 waypoints", resend=False)
    # The stored mission, read back: the last item at its place.
    mp.until("wp list", LINE + r"16 3 (-?[\d.]+) (-?[\d.]+) ",
             lambda m: distance_m(float(m.group(1)), float(m.group(2)), *wps[1]) < 0.1)

    mp.until("arm throttle", LINE + "ARMED$")
    mp.until("mode AUTO", r"Mode AUTO")
    mp.until("status MISSION_CURRENT", rf"MISSION_CURRENT \{{seq : 2, total : 2, mission_state : {MISSION_COMPLETE}")
    wait_near(mp, wps[1], THERE_VEHICLE_S)

    mp.until("mode GUIDED", r"Mode GUIDED")
    goal = lat_lon(START_EAST_M, START_NORTH_M + 8.0)
    mp.until(f"guided {goal[0]:.8f} {goal[1]:.8f} 0", r"Got COMMAND_ACK: DO_REPOSITION: ACCEPTED")
    wait_near(mp, goal, GOTO_VEHICLE_S)

    mp.until("vehicle 1:191", r"Set vehicle 1:191")
    mp.until(None, r"Received \d+ parameters")
    # The guidance's own list (MPC_CORR is no vehicle parameter).
    mp.until("param show MPC_CORR", r"MPC_CORR\s+0\.0\b")
    # A set's success is silent: the set and the show are typed again together until it shows.
    mp.until("param set MPC_R_OVER_Q 3\nparam show MPC_R_OVER_Q", r"MPC_R_OVER_Q\s+3\.0\b")
    mp.until("vehicle 1:1", r"Set vehicle 1:1")
    mp.until("disarm", LINE + "DISARMED$")


PASSPHRASE = "flowguide-sea-trial"  # one word: MAVProxy takes the first


@pytest.fixture
def signing_sitl(tmp_path):
    """Vehicle + guidance as `client_sitl`; the vehicle takes SETUP_SIGNING (it has no key
    yet), the guidance signs on the key MAVProxy derives from PASSPHRASE (its SHA-256)."""
    import hashlib

    from conftest import CLIENT_CONFIG, CLIENT_SPEEDUP, Sitl
    key_file = tmp_path / "flowguide-signing.key"
    key_file.write_text(hashlib.sha256(PASSPHRASE.encode()).hexdigest() + "\n")
    extra = (f'[vehicle.signing]\nallow_setup = true\n'
             f'[guidance.signing]\nkey_file = "{key_file}"\n')
    s = Sitl(tmp_path, speedup=CLIENT_SPEEDUP, base_config=CLIENT_CONFIG, extra_config=extra)
    yield s
    s.close()


def test_mavproxy_signing_setup_then_flies_a_mission_signed_end_to_end(signing_sitl):
    """`signing setup PASSPHRASE` as the ArduPilot docs give it: the vehicle takes the key over
    the link that does not sign yet, signs from then on (its STATUSTEXT arrives signed with the
    new key), and MAVProxy, the vehicle and the guidance fly a mission all signed."""
    mp = MavProxy(signing_sitl.url, signing_sitl.tmp / "mavproxy.log")
    try:
        mp.until(None, r"Detected vehicle 1:1 on link 0")
        mp.until(f"signing setup {PASSPHRASE}", r"Signing key set", resend=False)
        home = lat_lon(START_EAST_M, START_NORTH_M)
        wps = [lat_lon(START_EAST_M + 8.0, START_NORTH_M)]
        write_waypoints(signing_sitl.tmp / "mission.txt", home, wps)
        mp.until("wp load mission.txt", r"Sent all 2 waypoints", resend=False)
        mp.until("arm throttle", LINE + "ARMED$")
        mp.until("mode AUTO", r"Mode AUTO")
        mp.until("status MISSION_CURRENT",
                 rf"MISSION_CURRENT \{{seq : 1, total : 1, mission_state : {MISSION_COMPLETE}")
        wait_near(mp, wps[0], THERE_VEHICLE_S)
        mp.until("mode GUIDED", r"Mode GUIDED")
        goal = lat_lon(START_EAST_M, START_NORTH_M)
        mp.until(f"guided {goal[0]:.8f} {goal[1]:.8f} 0", r"Got COMMAND_ACK: DO_REPOSITION: ACCEPTED")
        wait_near(mp, goal, GOTO_VEHICLE_S)
        mp.until("disarm", LINE + "DISARMED$")
    finally:
        mp.close()
        print("".join(f"mavproxy: {line}\n" for line in mp.lines))
    signing_sitl.close()
    log = (signing_sitl.tmp / "vehicle.log").read_text()
    links = re.findall(r"vehicle signing on (\S+): (\d+) sent signed, (\d+) accepted, refused "
                       r"(\d+) unsigned, (\d+) bad signatures, (\d+) replays", log)
    assert len(links) == 2, log[-2000:]  # the ground station's link and the companion's
    for link, signed_out, accepted, _unsigned, bad, replays in links:
        assert int(signed_out) > 0 and int(accepted) > 0, link
        assert (int(bad), int(replays)) == (0, 0), link
    guide = (signing_sitl.tmp / "guidance.log").read_text()
    assert re.search(r"signing: \d+ sent signed, [1-9]\d* accepted", guide), guide[-2000:]
