"""MAVSDK-Python (the classic gRPC API, `mavsdk-grpc`, with the mavsdk_server its wheel ships)
flies the vehicle as it flies an ArduPilot Rover: connect, telemetry, version, a raw mission
uploaded and started in AUTO, then `goto_location` in GUIDED. Unmodified: MAVSDK addresses the
autopilot (component 1) as it always does, with its own system id 245."""

import asyncio
import math
import socket
import subprocess
from pathlib import Path

import mavsdk_grpc
from mavsdk_grpc import System
from mavsdk_grpc.info import InfoError
from mavsdk_grpc.mission_raw import MissionItem
from mavsdk_grpc.telemetry import FixType, FlightMode

from conftest import GOTO_TIMEOUT_S, START_EAST_M, START_NORTH_M, distance_m, lat_lon, wait_until

SERVER = Path(mavsdk_grpc.__file__).parent / "bin" / "mavsdk_server"
# Every wait polls a state until it holds; this is its generous overall limit (wall seconds).
TIMEOUT_S = 60.0
# Arrival, as the vehicle's WP_RADIUS (2 m) plus the distance the boat covers between two
# position reports.
ARRIVED_M = 3.0
FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT_INT = 0, 6
NAV_WAYPOINT, NAV_LOITER_UNLIM = 16, 17
AMSL_M = 1.0  # GLOBAL_POSITION_INT's altitude: the origin's 0 m + the antenna's 1 m


def free_tcp_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def item(seq, lat, lon, frame=FRAME_GLOBAL_RELATIVE_ALT_INT, current=0, command=NAV_WAYPOINT):
    """An item as MAVSDK's mission plugin makes it: yaw (param4) NaN, "keep the heading"."""
    return MissionItem(seq, frame, command, current, 1, 0.0, 0.0, 0.0, float("nan"),
                       int(round(lat * 1e7)), int(round(lon * 1e7)), 0.0, 0)


async def first(stream, cond=lambda x: True, timeout_s=TIMEOUT_S):
    """The first value of a telemetry stream for which `cond` holds."""
    async def go():
        async for v in stream:
            if cond(v):
                return v
    return await asyncio.wait_for(go(), timeout_s)


async def fly(drone, out):
    await asyncio.wait_for(drone.connect(), TIMEOUT_S)
    await first(drone.core.connection_state(), lambda s: s.is_connected)
    out("connected")
    pos = await first(drone.telemetry.position())
    out(f"position {pos}")
    gps = await first(drone.telemetry.gps_info())
    out(f"gps_info {gps}")
    assert gps.fix_type == FixType.FIX_3D and gps.num_satellites > 0
    att = await first(drone.telemetry.attitude_euler())
    out(f"attitude_euler {att}")
    bat = await first(drone.telemetry.battery())
    out(f"battery {bat}")
    assert bat.voltage_v > 0 and 0 < bat.remaining_percent <= 100
    health = await first(drone.telemetry.health(), lambda h: h.is_armable)
    out(f"health {health}")
    assert health.is_global_position_ok and health.is_home_position_ok

    loop = asyncio.get_running_loop()
    deadline = loop.time() + TIMEOUT_S
    while True:  # InformationNotReceivedYet until AUTOPILOT_VERSION has come
        try:
            version = await drone.info.get_version()
            break
        except InfoError:
            assert loop.time() < deadline, "no AUTOPILOT_VERSION"
            await asyncio.sleep(0.5)
    out(f"info.get_version {version}")
    assert (version.flight_sw_major, version.flight_sw_minor) == (4, 5)

    # Item 0 is the home placeholder MAVSDK's docs ask for on ArduPilot.
    start = (pos.latitude_deg, pos.longitude_deg)
    wp1 = lat_lon(START_EAST_M + 8.0, START_NORTH_M)
    wp2 = lat_lon(START_EAST_M + 8.0, START_NORTH_M + 8.0)
    # A waypoint and a loiter with NaN yaws, as MAVSDK and QGC send them: taken.
    loiter = [item(0, *start, frame=FRAME_GLOBAL, current=1), item(1, *wp1),
              item(2, *wp2, command=NAV_LOITER_UNLIM)]
    await drone.mission_raw.upload_mission(loiter)
    back = await drone.mission_raw.download_mission()
    out(f"mission_raw.download_mission: {len(back)} items, item 2 command {back[2].command}")
    assert len(back) == 3 and back[2].command == NAV_LOITER_UNLIM and math.isnan(back[2].param4)
    plan = [item(0, *start, frame=FRAME_GLOBAL, current=1), item(1, *wp1), item(2, *wp2)]
    await drone.mission_raw.upload_mission(plan)
    out("mission_raw.upload_mission: 3 items")
    back = await drone.mission_raw.download_mission()
    out(f"mission_raw.download_mission: {len(back)} items, item 2 x={back[2].x} y={back[2].y}")
    assert len(back) == 3 and (back[2].x, back[2].y) == (plan[2].x, plan[2].y)

    await drone.action.arm()
    await first(drone.telemetry.armed(), bool)
    out("armed")
    # EXTENDED_SYS_STATE is not streamed (as ArduPilot): MAVSDK's action plugin asks for it at
    # 1 Hz when it starts, so it answers from here on.
    landed = await first(drone.telemetry.landed_state())
    out(f"landed_state {landed}")
    await drone.mission_raw.start_mission()
    mode = await first(drone.telemetry.flight_mode(), lambda m: m == FlightMode.MISSION)
    out(f"flight_mode {mode}")
    progress = await first(drone.mission_raw.mission_progress(),
                           lambda p: p.current == p.total == len(plan))
    out(f"mission_progress {progress}")
    here = await first(drone.telemetry.position(),
                       lambda p: distance_m(p.latitude_deg, p.longitude_deg, *wp2) < ARRIVED_M)
    out(f"position at the last waypoint {here}")

    goal = lat_lon(START_EAST_M, START_NORTH_M + 8.0)
    await drone.action.goto_location(*goal, AMSL_M, 0.0)
    mode = await first(drone.telemetry.flight_mode(), lambda m: m == FlightMode.OFFBOARD)
    out(f"action.goto_location -> flight_mode {mode}")
    here = await first(drone.telemetry.position(),
                       lambda p: distance_m(p.latitude_deg, p.longitude_deg, *goal) < ARRIVED_M,
                       GOTO_TIMEOUT_S)
    out(f"position at the goto point {here}")
    await drone.action.disarm()
    await first(drone.telemetry.armed(), lambda a: not a)
    out("disarmed")


def wait_for_log(path, line, timeout_s):
    """Waits until the text file `path` contains `line`; fails with the file's text."""
    if not wait_until(lambda: line in path.read_text(errors="replace"), timeout_s, step=0.1):
        raise AssertionError(f"{path.name} never said {line!r}:\n{path.read_text(errors='replace')}")


def test_mavsdk_connects_uploads_flies_the_mission_and_goes_to_a_point(client_vehicle):
    # mavsdk_server 4.0.5 opens its gRPC port once it has discovered an autopilot, and never
    # does if the first heartbeat of the system it hears is another component's (the
    # guidance's, 191): its log stops at "Discovered component Companion Computer". So the
    # server is started against the vehicle alone, and the guidance once the server says the
    # system is discovered (docs/mavlink.md, MAVSDK).
    sitl = client_vehicle
    port = free_tcp_port()
    log_path = sitl.tmp / "mavsdk_server.log"
    log = open(log_path, "w")
    server = subprocess.Popen([str(SERVER), "-p", str(port), f"udpin://127.0.0.1:{sitl.gcs_port}"],
                              stdout=log, stderr=subprocess.STDOUT)
    try:
        wait_for_log(log_path, "System discovered", TIMEOUT_S)
        sitl.start_guidance()
        asyncio.run(fly(System(mavsdk_server_address="127.0.0.1", port=port),
                        lambda line: print("mavsdk:", line)))
    finally:
        server.terminate()
        server.wait(timeout=10)
        log.close()
