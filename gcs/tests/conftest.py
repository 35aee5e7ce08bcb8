"""Fixtures: a bundled SITL vehicle and a flowguide guidance, as separate processes on free
local UDP ports, the way a user runs them. The binaries come from `cargo build --release
--workspace` (scripts/test builds them first)."""

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
GCS_DIR = ROOT / "gcs"
sys.path.insert(0, str(GCS_DIR))
os.environ["MAVLINK20"] = "1"

# The cargo profile whose binaries are tested: `release` by default, `ci` under scripts/test.
PROFILE = os.environ.get("FLOWGUIDE_BIN_PROFILE", "release")
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / PROFILE
SITL = TARGET / "flowguide-sitl"
GUIDE = TARGET / "flowguide"

# The vehicle starts 10 m east of the station at model (0.5, 0.5), so a flight takes seconds.
TEST_CONFIG = """
[mpc]
horizon = 4.0
r_over_q = 2.0
[scenario]
start = [0.6, 0.5]
[vehicle]
speedup = {speedup}
# Fewer named values than the default 5 Hz: at speedup 100 pymavlink on a busy 2-core host
# must still read everything before its socket queue overflows.
named_value_rate_hz = 2.0
"""


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Sitl:
    """A running vehicle + guidance pair."""

    def __init__(self, tmp, speedup=100, extra_config="", guidance=True, base_config=TEST_CONFIG):
        if not SITL.exists() or not GUIDE.exists():
            pytest.fail(f"build first: cargo build --profile {PROFILE} --workspace ({SITL} missing)")
        self.tmp = tmp
        self.config = tmp / "sitl.toml"
        self.config.write_text(base_config.format(speedup=speedup) + extra_config)
        self.gcs_port, self.companion_port = free_port(), free_port()
        self.url = f"udpin:127.0.0.1:{self.gcs_port}"
        self.state_dir = tmp / "state"
        self.vehicle_tlog = tmp / "vehicle.tlog"
        self.vehicle = None
        self.start_vehicle()
        self.guidance = None
        if guidance:
            self.start_guidance()

    def start_vehicle(self):
        self.vehicle = subprocess.Popen(
            [str(SITL), "--config", str(self.config), "--gcs", f"udpout:127.0.0.1:{self.gcs_port}",
             "--companion", f"udpin:127.0.0.1:{self.companion_port}", "--tlog", str(self.vehicle_tlog),
             "--state-dir", str(self.tmp / "vehicle-state")],
            stderr=open(self.tmp / "vehicle.log", "a"))

    def start_guidance(self):
        self.guidance = subprocess.Popen(
            [str(GUIDE), "guide", "--config", str(self.config), "--vehicle",
             f"udpout:127.0.0.1:{self.companion_port}", "--state-dir", str(self.state_dir),
             "--tlog", str(self.tmp / "guidance.tlog")],
            stderr=open(self.tmp / "guidance.log", "a"))

    def stop_guidance(self):
        self.guidance.send_signal(signal.SIGINT)
        self.guidance.wait(timeout=10)

    def close(self):
        for p in (self.guidance, self.vehicle):
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in (self.guidance, self.vehicle):
            if p is not None:
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()


@pytest.fixture
def sitl(tmp_path):
    s = Sitl(tmp_path)
    yield s
    s.close()


@pytest.fixture
def gcs(sitl):
    """A pymavlink connection that has seen the vehicle and the guidance."""
    import fgcs
    m = fgcs.connect(sitl.url)
    fgcs.wait(m, "HEARTBEAT", fgcs.from_guidance, timeout=10, what="the guidance heartbeat")
    yield m
    m.close()


# The real-client tests (test_client_*.py): clients pace themselves by the wall clock (MAVSDK's
# 3 s heartbeat timeout, DroneKit's 1 Hz loops, GUID_TIMEOUT), so the vehicle runs near real
# time; a nearly still current and a 1 m/s thrust limit (umax 0.8 L / T_s) make each leg a few
# seconds long.
CLIENT_SPEEDUP = 2
# The limit (wall s) for the guidance's goto in the client tests: the MPC spreads its energy
# over its horizon, so the 8 m of each test's goto take about 100 s of vehicle time (measured in
# the MAVSDK test: 50 s of wall time at CLIENT_SPEEDUP, where the other waits allow 60).
GOTO_TIMEOUT_S = 120.0
# The same goto's budget in vehicle time, for a test that reads the vehicle's clock: twice the
# ~105 s measured (MAVProxy test), so a goto never taken (the boat keeps its old station) fails
# here, not at a wall-clock limit that a slow host also trips.
GOTO_VEHICLE_S = 200.0
CLIENT_CONFIG = "[flow]\namplitude = 0.001\n" + TEST_CONFIG.replace("[mpc]\n", "[mpc]\numax = 0.8\n")
EARTH_RADIUS_M = 6371000.0
ORIGIN_LAT, ORIGIN_LON = -35.363261, 149.165230
# Where the vehicle boots (both configs' start), metres east and north of the origin.
START_EAST_M, START_NORTH_M = 60.0, 50.0


def lat_lon(east_m, north_m):
    """Degrees of the point `east_m`, `north_m` metres from the model origin (docs/frames.md)."""
    import math
    lat = ORIGIN_LAT + math.degrees(north_m / EARTH_RADIUS_M)
    lon = ORIGIN_LON + math.degrees(east_m / (EARTH_RADIUS_M * math.cos(math.radians(ORIGIN_LAT))))
    return lat, lon


def distance_m(lat_a, lon_a, lat_b, lon_b):
    """Metres between two nearby points (local tangent plane)."""
    import math
    north = math.radians(lat_b - lat_a) * EARTH_RADIUS_M
    east = math.radians(lon_b - lon_a) * EARTH_RADIUS_M * math.cos(math.radians(ORIGIN_LAT))
    return math.hypot(north, east)


@pytest.fixture
def client_sitl(tmp_path, request):
    """Vehicle + guidance at CLIENT_SPEEDUP; `extra` config text via indirect parametrisation."""
    s = Sitl(tmp_path, speedup=CLIENT_SPEEDUP, base_config=CLIENT_CONFIG,
             extra_config=getattr(request, "param", ""))
    yield s
    s.close()


@pytest.fixture
def client_vehicle(tmp_path):
    """The vehicle alone at CLIENT_SPEEDUP, as `client_sitl`; the test starts the guidance
    (`start_guidance()`) when it is ready for it."""
    s = Sitl(tmp_path, speedup=CLIENT_SPEEDUP, base_config=CLIENT_CONFIG, guidance=False)
    yield s
    s.close()


def wait_until(cond, timeout, step=0.05):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if cond():
            return True
        time.sleep(step)
    return False
