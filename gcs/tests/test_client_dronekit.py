"""DroneKit (`dronekit2` 3.0.0, the maintained fork of DroneKit-Python) runs the script its
examples teach against the vehicle and the guidance: `connect(wait_ready=True)`, the vehicle's
attributes, `commands` uploaded and downloaded, the mission flown in AUTO, then `simple_goto`
in GUIDED from a 1 Hz loop. Unmodified: DroneKit addresses the system (component 0) with
legacy MISSION_ITEM / MISSION_REQUEST, as it always does."""

import time

from dronekit import Command, LocationGlobalRelative, VehicleMode, connect
from pymavlink import mavutil

from conftest import GOTO_TIMEOUT_S, START_EAST_M, START_NORTH_M, distance_m, lat_lon

mav = mavutil.mavlink
# Every wait polls a state until it holds; this is its generous overall limit (wall seconds).
TIMEOUT_S = 60.0
ARRIVED_M = 3.0  # WP_RADIUS (2 m) plus a position report's travel
LOOP_S = 1.0
FLOAT32_M = 1.5  # the 1 Hz loop of DroneKit's examples


def poll(cond, what, every=0.2):
    deadline = time.time() + TIMEOUT_S
    while not cond():
        assert time.time() < deadline, f"DroneKit never saw {what}"
        time.sleep(every)


def insist(act, cond, what, every=1.0):
    """`act` (a setting DroneKit sends once, never again) repeated each `every` s until `cond`."""
    deadline = time.time() + TIMEOUT_S
    while True:
        act()
        resend = time.time() + every
        while time.time() < resend:
            if cond():
                return
            assert time.time() < deadline, f"DroneKit never saw {what}"
            time.sleep(0.2)


def set_mode(vehicle, name):
    insist(lambda: setattr(vehicle, "mode", VehicleMode(name)), lambda: vehicle.mode.name == name, name)


def set_armed(vehicle, armed):
    insist(lambda: setattr(vehicle, "armed", armed), lambda: vehicle.armed == armed,
           "armed" if armed else "disarmed")


def waypoint(lat, lon):
    return Command(0, 0, 0, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, mav.MAV_CMD_NAV_WAYPOINT,
                   0, 0, 0, 0, 0, 0, lat, lon, 0)


def downloaded(vehicle):
    cmds = vehicle.commands
    cmds.download()
    cmds.wait_ready(timeout=TIMEOUT_S)
    return [(c.command, c.x, c.y) for c in cmds]


def stored(items, points):
    """Whether the downloaded `items` are NAV_WAYPOINTs at `points` (legacy MISSION_ITEM carries
    degrees as float32: 1.4 m steps of longitude here)."""
    return len(items) == len(points) and all(
        cmd == mav.MAV_CMD_NAV_WAYPOINT and distance_m(lat, lon, *p) < FLOAT32_M
        for (cmd, lat, lon), p in zip(items, points))


def near(vehicle, point):
    here = vehicle.location.global_frame
    return distance_m(here.lat, here.lon, *point) < ARRIVED_M


def test_dronekit_connects_uploads_commands_flies_auto_and_simple_goto(client_sitl):
    out = lambda line: print("dronekit:", line)
    vehicle = connect(client_sitl.url, wait_ready=True, timeout=TIMEOUT_S, heartbeat_timeout=TIMEOUT_S)
    try:
        out(f"connected: mode {vehicle.mode.name}, armed {vehicle.armed}")
        poll(lambda: vehicle.version.major is not None, "AUTOPILOT_VERSION")
        out(f"version {vehicle.version}, mission_int {vehicle.capabilities.mission_int}")
        assert (vehicle.version.major, vehicle.version.minor) == (4, 5)
        out(f"location.global_frame {vehicle.location.global_frame}")
        out(f"gps_0 {vehicle.gps_0}")
        out(f"attitude {vehicle.attitude}")
        out(f"groundspeed {vehicle.groundspeed}, heading {vehicle.heading}, battery {vehicle.battery}")
        assert vehicle.location.global_frame.lat is not None and vehicle.gps_0.fix_type == 3
        poll(lambda: vehicle.is_armable, "is_armable")
        out(f"is_armable {vehicle.is_armable}, ekf_ok {vehicle.ekf_ok}")

        wps = [lat_lon(START_EAST_M + 8.0, START_NORTH_M), lat_lon(START_EAST_M + 8.0, START_NORTH_M + 8.0)]
        cmds = vehicle.commands
        cmds.download()
        cmds.wait_ready(timeout=TIMEOUT_S)
        out(f"home_location {vehicle.home_location}")
        cmds.clear()
        for p in wps:
            cmds.add(waypoint(*p))
        cmds.upload(timeout=TIMEOUT_S)
        # upload() does not wait for the vehicle's MISSION_ACK: read the stored mission back.
        poll(lambda: stored(downloaded(vehicle), wps), "the uploaded commands downloaded back", every=1.0)
        out(f"commands downloaded: {downloaded(vehicle)}")

        set_mode(vehicle, "AUTO")
        set_armed(vehicle, True)
        out(f"mode {vehicle.mode.name}, armed {vehicle.armed}")
        poll(lambda: vehicle.commands.next == len(wps) and near(vehicle, wps[-1]), "the last waypoint reached")
        out(f"commands.next {vehicle.commands.next} at {vehicle.location.global_frame}")

        set_mode(vehicle, "GUIDED")
        goal = lat_lon(START_EAST_M, START_NORTH_M + 8.0)
        deadline = time.time() + GOTO_TIMEOUT_S
        while not near(vehicle, goal):
            assert time.time() < deadline, "simple_goto never arrived"
            vehicle.simple_goto(LocationGlobalRelative(*goal, 0))
            out(f"simple_goto: at {vehicle.location.global_frame}, groundspeed {vehicle.groundspeed:.2f}")
            time.sleep(LOOP_S)
        out(f"arrived: {vehicle.location.global_frame}")
        set_armed(vehicle, False)
    finally:
        vehicle.close()
