"""Shared ground-station helpers for the flowguide pymavlink scripts.

The vehicle (system 1, component 1) is an ArduPilot-Rover-like boat; the guidance is component
191 on the same system, reached through the vehicle's MAVLink routing. Missions, parameters and
DO_REPOSITION go to component 191; modes and arming to component 1.

Frames: the flow model's x is east and y north (model units); LOCAL_NED north = y * L and
east = x * L, with L the guidance parameter FG_LEN_SCALE (metres per model unit).
"""

import os
import sys
import time
import tomllib

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

mav = mavutil.mavlink
GUIDANCE = 191
AUTOPILOT = 1
COMMANDS = {
    "waypoint": mav.MAV_CMD_NAV_WAYPOINT,
    "loiter_time": mav.MAV_CMD_NAV_LOITER_TIME,
    "loiter_unlim": mav.MAV_CMD_NAV_LOITER_UNLIM,
}


class GcsError(Exception):
    """A request that was refused or never answered."""


def script(main):
    """Runs a script's `main()` and exits with its code; a GcsError (a request refused or never
    answered) is printed and exits 1."""
    try:
        code = main()
    except GcsError as e:
        print(f"error: {e}", file=sys.stderr)
        code = 1
    sys.exit(code)


def add_connect_args(ap):
    """The connection options every script takes: --connect URL and --key-file FILE."""
    ap.add_argument("--connect", default="udpin:127.0.0.1:14550")
    ap.add_argument("--key-file", help="MAVLink 2 signing key (64 hex digits), for a guidance "
                    "with [guidance.signing]")


def read_key(path):
    """The 32-byte signing key of a key file (64 hexadecimal digits); never printed."""
    try:
        with open(path) as f:
            text = f.read().strip()
    except OSError as e:
        raise GcsError(f"cannot read the key file {path}: {e.strerror}") from None
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b""
    if len(key) != 32:
        raise GcsError(f"the key file {path} must hold 64 hexadecimal digits")
    return key


def connect(url, timeout=15.0, guidance=True, key_file=None):
    """Opens `url` as system 255 / component 190 and waits for the vehicle's heartbeat (and,
    with `guidance`, the guidance's, forwarded by the vehicle). With `key_file` every frame
    sent is signed (MAVLink 2 signing) and the vehicle's unsigned frames are still read."""
    m = mavutil.mavlink_connection(url, source_system=255, source_component=190)
    if key_file is not None:
        m.setup_signing(read_key(key_file), sign_outgoing=True,
                        allow_unsigned_callback=lambda mav, msg_id: True)
    deadline = time.time() + timeout
    seen = set()
    want = {AUTOPILOT, GUIDANCE} if guidance else {AUTOPILOT}
    while time.time() < deadline:
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
        if hb is None:
            continue
        seen.add(hb.get_srcComponent())
        if hb.get_srcComponent() == AUTOPILOT:
            m.target_system, m.target_component = hb.get_srcSystem(), AUTOPILOT
        if want <= seen:
            return m
    missing = " and ".join(sorted({AUTOPILOT: "vehicle", GUIDANCE: "guidance"}[c] for c in want - seen))
    raise GcsError(f"no {missing} heartbeat on {url} within {timeout} s")


def wait(m, types, cond=lambda msg: True, timeout=10.0, what=None):
    """The next message of `types` satisfying `cond`, or GcsError after `timeout` seconds."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        msg = m.recv_match(type=types, blocking=True, timeout=max(0.05, deadline - time.time()))
        if msg is not None and cond(msg):
            return msg
    raise GcsError(f"timed out waiting for {what or types}")


def from_guidance(msg):
    return msg.get_srcComponent() == GUIDANCE


def command_long(m, comp, cmd, *params, timeout=1.5, tries=3):
    """Sends COMMAND_LONG to (1, comp) and returns the COMMAND_ACK result. UDP may lose a
    datagram: like any GCS it sends again (confirmation + 1) when no answer comes."""
    p = list(params) + [0.0] * (7 - len(params))
    for confirmation in range(tries):
        m.mav.command_long_send(m.target_system, comp, cmd, confirmation, *p)
        try:
            ack = wait(m, "COMMAND_ACK", lambda a: a.command == cmd and a.get_srcComponent() == comp,
                       timeout, what=f"COMMAND_ACK for {cmd}")
            return ack.result
        except GcsError:
            continue
    raise GcsError(f"no COMMAND_ACK for {cmd} after {tries} tries")


def set_guided_and_arm(m, timeout=10.0):
    """GUIDED, then armed, both re-sent each second until the heartbeat shows them."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        if m.flightmode != "GUIDED":
            m.set_mode("GUIDED")
        if not m.motors_armed():
            m.arducopter_arm()
        resend = min(deadline, time.time() + 1.0)
        while time.time() < resend:
            hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=max(0.05, resend - time.time()))
            if hb is not None and hb.get_srcComponent() == AUTOPILOT and m.flightmode == "GUIDED" \
                    and m.motors_armed():
                return
    raise GcsError("the vehicle did not show GUIDED and ARMED")


def tlog_sent(path, types, comp=GUIDANCE):
    """The messages of `types` a .tlog holds from component `comp`, in order (for
    a component's own .tlog: what it sent, lost on the wire or not)."""
    log = mavutil.mavlink_connection(str(path))
    sent = []
    while (msg := log.recv_match(type=types)) is not None:
        if msg.get_srcComponent() == comp:
            sent.append(msg)
    return sent


def tlog_statustexts(path):
    """The STATUSTEXT texts a component's .tlog holds, in order (what it sent, lost or not)."""
    log = mavutil.mavlink_connection(str(path))
    texts = []
    while (msg := log.recv_match(type="STATUSTEXT")) is not None:
        texts.append(msg.text)
    return texts


def params(m, timeout=5.0):
    """Every guidance parameter, {name: value}."""
    m.mav.param_request_list_send(m.target_system, GUIDANCE)
    out, count = {}, None
    deadline = time.time() + timeout
    while time.time() < deadline and (count is None or len(out) < count):
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if p is not None and from_guidance(p):
            out[p.param_id] = p.param_value
            count = p.param_count
    if count is None or len(out) < count:
        raise GcsError(f"got {len(out)} of {count} parameters")
    return out


def param_get(m, name, timeout=3.0, tries=3):
    for _ in range(tries):
        m.mav.param_request_read_send(m.target_system, GUIDANCE, name.encode(), -1)
        try:
            return wait(m, "PARAM_VALUE", lambda p: from_guidance(p) and p.param_id == name,
                        timeout / tries, what=f"PARAM_VALUE {name}").param_value
        except GcsError:
            continue
    raise GcsError(f"no PARAM_VALUE for {name} after {tries} requests")


def param_set(m, name, value, timeout=1.5, tries=3):
    """Sets a parameter (sent again if no answer comes). Returns (value now, refusal text or
    None)."""
    refusal = None
    for _ in range(tries):
        m.mav.param_set_send(m.target_system, GUIDANCE, name.encode(), float(value),
                             mav.MAV_PARAM_TYPE_REAL32)
        deadline = time.time() + timeout
        while time.time() < deadline:
            msg = m.recv_match(type=["PARAM_VALUE", "STATUSTEXT"], blocking=True, timeout=0.5)
            if msg is None or not from_guidance(msg):
                continue
            if msg.get_type() == "STATUSTEXT":
                if name in msg.text:
                    refusal = msg.text
            elif msg.param_id == name:
                # A refusal's STATUSTEXT comes just before the PARAM_VALUE with the old value.
                return msg.param_value, refusal
    raise GcsError(f"no PARAM_VALUE for {name} after {tries} tries")


def load_mission(path):
    """A mission file (TOML: `duration`, `[[item]]` with command and model / ned_m / latlon)."""
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    return doc.get("duration"), doc["item"]


def item_wire(i, spec, len_scale):
    """(frame, command, param1, param2, x, y) of a mission-file item."""
    cmd = COMMANDS[spec["command"]]
    p1 = float(spec.get("hold_s", 0.0)) if spec["command"] == "loiter_time" else 0.0
    p2 = float(spec.get("radius_m", 0.0)) if spec["command"] == "waypoint" else 0.0
    if "latlon" in spec:
        lat, lon = spec["latlon"]
        return mav.MAV_FRAME_GLOBAL_INT, cmd, p1, p2, round(lat * 1e7), round(lon * 1e7)
    if "ned_m" in spec:
        north, east = spec["ned_m"]
    else:
        x, y = spec["model"]
        north, east = y * len_scale, x * len_scale
    return mav.MAV_FRAME_LOCAL_NED, cmd, p1, p2, round(north * 1e4), round(east * 1e4)


def upload(m, wires, timeout=5.0):
    """Uploads (frame, command, p1, p2, x, y) items; returns the MISSION_ACK result."""
    first = None
    for _ in range(3):
        m.mav.mission_count_send(m.target_system, GUIDANCE, len(wires), mav.MAV_MISSION_TYPE_MISSION)
        try:
            first = wait(m, ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"],
                         from_guidance, 1.5, what="the first mission request")
            break
        except GcsError:
            continue
    if first is None:
        raise GcsError("no answer to MISSION_COUNT")
    while True:
        if first is not None:
            msg, first = first, None
        else:
            msg = wait(m, ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"],
                       from_guidance, timeout, what="the mission upload")
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        frame, cmd, p1, p2, x, y = wires[msg.seq]
        m.mav.mission_item_int_send(m.target_system, GUIDANCE, msg.seq, frame, cmd,
                                    int(msg.seq == 0), 1, p1, p2, 0, 0, x, y, 0.0,
                                    mav.MAV_MISSION_TYPE_MISSION)


def download(m, timeout=5.0):
    """The guidance's mission as MISSION_ITEM_INT messages."""
    m.mav.mission_request_list_send(m.target_system, GUIDANCE, mav.MAV_MISSION_TYPE_MISSION)
    n = wait(m, "MISSION_COUNT", from_guidance, timeout).count
    items = []
    for seq in range(n):
        m.mav.mission_request_int_send(m.target_system, GUIDANCE, seq, mav.MAV_MISSION_TYPE_MISSION)
        items.append(wait(m, "MISSION_ITEM_INT", lambda i: from_guidance(i) and i.seq == seq,
                          timeout))
    m.mav.mission_ack_send(m.target_system, GUIDANCE, mav.MAV_MISSION_ACCEPTED,
                           mav.MAV_MISSION_TYPE_MISSION)
    return items


def position(m, timeout=5.0):
    """The next LOCAL_POSITION_NED of the vehicle."""
    return wait(m, "LOCAL_POSITION_NED", lambda p: p.get_srcComponent() == AUTOPILOT, timeout)


def watch(m, span_s, timeout=60.0):
    """Follows the vehicle for `span_s` seconds of vehicle time: the track [(tau, north, east)]
    and the first and last ENERGY values seen."""
    track, e0, e1 = [], None, None
    while not track or track[-1][0] - track[0][0] < span_s:
        msg = wait(m, ["LOCAL_POSITION_NED", "NAMED_VALUE_FLOAT"], timeout=timeout)
        if msg.get_type() == "LOCAL_POSITION_NED":
            if msg.get_srcComponent() == AUTOPILOT:
                track.append((msg.time_boot_ms / 1000, msg.x, msg.y))
        elif msg.name == "ENERGY":
            e0 = msg.value if e0 is None else e0
            e1 = msg.value
    if e0 is None:
        raise GcsError("no ENERGY values while watching")
    return track, e0, e1


def named(m, name, timeout=5.0):
    """The next NAMED_VALUE_FLOAT called `name` (any component)."""
    return wait(m, "NAMED_VALUE_FLOAT", lambda v: v.name == name, timeout, what=name)
