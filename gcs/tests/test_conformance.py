"""Conformance against an independent MAVLink implementation: pymavlink's definitions of the
common and ardupilotmega dialects.

Routing: every message type of both dialects, with random field values (enum fields get any
value of their width, so most are outside their enum), crosses the vehicle from a ground-station
socket to a companion socket, and a fresh one of the same type from the companion back to the
ground station. Variants per type: MAVLink 2 unsigned, MAVLink 2 signed, MAVLink 2 with every
field zero but the targets (its payload cut to a byte or two, as MAVLink 2 allows), and
MAVLink 1 where the id fits in a byte. Frames with target fields are addressed to the far
socket, the others are broadcasts. Each frame must arrive byte for byte. A frame not seen is
sent again (the same bytes), up to `ROUNDS` times, so a datagram lost on a loaded host does not
count as a routing failure.

Commands: a sample of command ids (the vehicle's own, common ones it does not do, ArduPilot-only
ones, ids in no dialect) goes to the vehicle and to the guidance as COMMAND_LONG and as
COMMAND_INT; every one must be answered with a COMMAND_ACK of the same command id, re-sent until
the answer comes.

The routing and command tests print their tables (pytest -s).
"""

import random
import struct
import socket
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega, common

from conftest import Sitl

SEED = 14
# A frame is lost if it has not arrived after this many sends of its bytes.
ROUNDS = 6
# How long a round waits for the frames still missing (s).
ROUND_WAIT_S = 1.0
GCS_ID = (255, 190)
COMPANION_ID = (1, 191)
KEY = bytes(range(32))

INT_RANGES = {
    "uint8_t": (0, 2**8 - 1), "int8_t": (-2**7, 2**7 - 1),
    "uint16_t": (0, 2**16 - 1), "int16_t": (-2**15, 2**15 - 1),
    "uint32_t": (0, 2**32 - 1), "int32_t": (-2**31, 2**31 - 1),
    "uint64_t": (0, 2**64 - 1), "int64_t": (-2**63, 2**63 - 1),
}


def field_value(ftype, n, rng, zero):
    """A value of a pymavlink field of type `ftype` (an array of `n` if n > 0)."""
    if ftype == "char":
        if zero:
            return b""
        return bytes(rng.randrange(0x21, 0x7F) for _ in range(max(n, 1)))

    def one():
        if zero:
            return 0.0 if ftype in ("float", "double") else 0
        if ftype in ("float", "double"):
            return rng.uniform(-1e6, 1e6)
        return rng.randint(*INT_RANGES[ftype])

    return [one() for _ in range(n)] if n else one()


def message(cls, rng, to, zero=False):
    """A `cls` message with random (or zero) fields, addressed to `to` where it has targets."""
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))
    kw = {name: field_value(ftype, lengths[name], rng, zero)
          for name, ftype in zip(cls.fieldnames, cls.fieldtypes)}
    # MAVLink's routing rule (mavgen's): target_system, and MANUAL_CONTROL's `target`.
    system_field = "target" if cls.msgname == "MANUAL_CONTROL" else "target_system"
    if system_field in kw:
        kw[system_field] = to[0]
    if "target_component" in kw:
        kw["target_component"] = to[1]
    return cls(**kw)


def dialect_types():
    """[(dialect name, message class)]: common's, then those only ardupilotmega has."""
    out = [("common", c) for _, c in sorted(common.mavlink_map.items())]
    out += [("ardupilotmega", c) for i, c in sorted(ardupilotmega.mavlink_map.items())
            if i not in common.mavlink_map]
    return out


def packer(src, signed):
    mav = ardupilotmega.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
    if signed:
        mav.signing.secret_key = KEY
        mav.signing.sign_outgoing = True
        mav.signing.link_id = 1
        mav.signing.timestamp = 1_000_000
    return mav


def frames(src, to, rng):
    """{bytes: (dialect, type name, variant)} of every variant of every type from `src`."""
    plain, signed = packer(src, False), packer(src, True)
    out = {}
    for dialect, cls in dialect_types():
        variants = [("v2", plain, False, False), ("v2 signed", signed, False, False),
                    ("v2 zero", plain, False, True)]
        if cls.id < 256:
            variants.append(("v1", plain, True, False))
        for variant, mav, v1, zero in variants:
            b = message(cls, rng, to, zero).pack(mav, force_mavlink1=v1)
            mav.seq = (mav.seq + 1) % 256
            out[b] = (dialect, cls.msgname, variant)
    return out


def relay(tx, rx, sent):
    """Sends every frame of `sent` on `tx` until it has arrived on `rx` byte for byte (at most
    ROUNDS times). Returns the frames that never arrived."""
    missing = dict(sent)
    rx.settimeout(0.05)
    for _ in range(ROUNDS):
        if not missing:
            break
        for k, b in enumerate(list(missing)):
            tx.send(b)
            if k % 20 == 19:
                drain(rx, missing, 0.01)
        drain(rx, missing, ROUND_WAIT_S)
    return missing


def drain(rx, missing, wait_s):
    """Reads `rx` for `wait_s` (or until nothing is missing), striking off what arrived."""
    deadline = time.time() + wait_s
    while missing and time.time() < deadline:
        try:
            data = rx.recv(65536)
        except socket.timeout:
            continue
        missing.pop(data, None)


def counts(sent, lost):
    """{dialect: (types all of whose variants arrived, types)}."""
    types = {}
    for dialect, name, _ in sent.values():
        types.setdefault(dialect, set()).add(name)
    bad = {(d, n) for d, n, _ in lost.values()}
    return {d: (sum((d, n) not in bad for n in names), len(names)) for d, names in types.items()}


@pytest.fixture
def vehicle(tmp_path):
    """The vehicle alone, at speedup 1 (little telemetry), with this test as its ground station
    and its companion."""
    s = Sitl(tmp_path, speedup=1, guidance=False)
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", s.gcs_port))
    companion = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    companion.connect(("127.0.0.1", s.companion_port))
    yield s, gcs, companion
    gcs.close()
    companion.close()
    s.close()


def introduce(gcs, companion, gcs_addr):
    """Heartbeats both ways until the vehicle has heard both sockets (its answers come back on
    each), so it has a route to each."""
    hb = {src: packer(src, False) for src in (GCS_ID, COMPANION_ID)}
    for sock, src, send in ((gcs, GCS_ID, lambda b: gcs.sendto(b, gcs_addr)),
                            (companion, COMPANION_ID, companion.send)):
        sock.settimeout(0.2)
        for _ in range(50):
            send(ardupilotmega.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(hb[src]))
            try:
                sock.recv(65536)
                break
            except socket.timeout:
                continue
        else:
            pytest.fail(f"the vehicle never answered {src}")


def test_every_message_crosses_the_vehicle_byte_for_byte(vehicle):
    s, gcs, companion = vehicle
    # The vehicle sends to the GCS port from its own ephemeral port: learn it from a heartbeat.
    gcs.settimeout(10)
    _, vehicle_addr = gcs.recvfrom(65536)
    introduce(gcs, companion, vehicle_addr)
    rng = random.Random(SEED)
    out = frames(GCS_ID, COMPANION_ID, rng)
    lost_out = relay(_SendTo(gcs, vehicle_addr), companion, out)
    back = frames(COMPANION_ID, GCS_ID, rng)
    lost_back = relay(companion, gcs, back)
    c_out, c_back = counts(out, lost_out), counts(back, lost_back)
    print("\nmessage types routed intact (all variants), ground station -> companion / back:")
    for d in c_out:
        print(f"  {d:14s} {c_out[d][0]:4d} / {c_out[d][1]:4d}   back {c_back[d][0]:4d} / {c_back[d][1]:4d}")
    lost = sorted(set(lost_out.values()) | set(lost_back.values()))
    for d, name, variant in lost:
        print(f"  lost: {d} {name} ({variant})")
    assert not lost, f"{len(lost)} frames lost: {lost[:20]}"


class _SendTo:
    """A bound socket sending to one address, with the `send` of a connected one."""

    def __init__(self, sock, addr):
        self.sock, self.addr = sock, addr

    def send(self, b):
        self.sock.sendto(b, self.addr)


# (command id, what it is)
COMMANDS = [
    (176, "DO_SET_MODE"), (400, "COMPONENT_ARM_DISARM"), (511, "SET_MESSAGE_INTERVAL"),
    (512, "REQUEST_MESSAGE"), (520, "REQUEST_AUTOPILOT_CAPABILITIES"), (300, "MISSION_START"),
    (192, "DO_REPOSITION"), (20, "NAV_RETURN_TO_LAUNCH"), (519, "REQUEST_PROTOCOL_VERSION"),
    (31000, "WAYPOINT_USER_1 (common)"), (42428, "DO_SEND_BANNER (ardupilotmega)"),
    (42424, "DO_START_MAG_CAL (ardupilotmega)"), (42651, "BATTERY_RESET (ardupilotmega)"),
    (43005, "GUIDED_CHANGE_SPEED (ardupilotmega)"), (1, "1 (no dialect)"),
    (12345, "12345 (no dialect)"), (39999, "39999 (no dialect)"), (65000, "65000 (no dialect)"),
]
RESULTS = {v: k[len("MAV_RESULT_"):] for k, v in vars(common).items()
           if k.startswith("MAV_RESULT_") and k != "MAV_RESULT_ENUM_END"}


def discard_late(m, types, quiet_s=0.5):
    """Reads `types` until none has come for `quiet_s`: late answers to an earlier query (a
    COMMAND_ACK names no request) are not taken for this one's."""
    while m.recv_match(type=types, blocking=True, timeout=quiet_s) is not None:
        pass


def answer(m, comp, cmd, as_int, tries=10, wait_s=1.0):
    """The COMMAND_ACK result of `cmd` sent to (1, comp), sent again until it comes; None if
    it never does."""
    discard_late(m, "COMMAND_ACK")
    for confirmation in range(tries):
        if as_int:
            m.mav.command_int_send(1, comp, 0, cmd, 0, 0, 0, 0, 0, 0, 0, 0, 0)
        else:
            m.mav.command_long_send(1, comp, cmd, confirmation, 0, 0, 0, 0, 0, 0, 0)
        deadline = time.time() + wait_s
        while time.time() < deadline:
            a = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.2)
            if a is not None and a.command == cmd and a.get_srcComponent() == comp \
                    and (a.target_system, a.target_component) == GCS_ID:
                return a.result
    return None


def test_every_command_is_answered(tmp_path):
    import fgcs
    s = Sitl(tmp_path, speedup=1)
    try:
        m = fgcs.connect(s.url)
        rows, unanswered = [], []
        for cmd, what in COMMANDS:
            row = [f"{cmd:6d} {what}"]
            for comp in (fgcs.AUTOPILOT, fgcs.GUIDANCE):
                for as_int in (False, True):
                    r = answer(m, comp, cmd, as_int)
                    row.append(RESULTS.get(r, str(r)) if r is not None else "none")
                    if r is None:
                        unanswered.append((cmd, comp, "COMMAND_INT" if as_int else "COMMAND_LONG"))
            rows.append(row)
        print("\ncommand | vehicle LONG | vehicle INT | guidance LONG | guidance INT")
        for r in rows:
            print(" | ".join(r))
        m.close()
        assert not unanswered, f"unanswered: {unanswered}"
    finally:
        s.close()


def until_answered(m, send, types, cond, tries=10, wait_s=1.0):
    """The first message of `types` satisfying `cond`, sending again until it comes."""
    discard_late(m, types)
    for _ in range(tries):
        send()
        deadline = time.time() + wait_s
        while time.time() < deadline:
            msg = m.recv_match(type=types, blocking=True, timeout=0.2)
            if msg is not None and cond(msg):
                return msg
    pytest.fail(f"no {types} answer after {tries} tries")


def test_what_ardupilot_ground_stations_ask_at_connect_is_answered(gcs):
    import fgcs
    mav = fgcs.mav
    from_vehicle = lambda msg: msg.get_srcComponent() == fgcs.AUTOPILOT  # noqa: E731
    banner = until_answered(
        gcs, lambda: gcs.mav.command_long_send(1, 1, mav.MAV_CMD_DO_SEND_BANNER, 0, 0, 0, 0, 0, 0, 0, 0),
        "STATUSTEXT", lambda t: from_vehicle(t) and t.text.startswith("ArduRover V"))
    # ArduPilot's first banner line names the firmware (MAVProxy reads the vehicle type there).
    assert "flowguide-sitl" in banner.text
    assert fgcs.command_long(gcs, 1, mav.MAV_CMD_DO_SEND_BANNER) == mav.MAV_RESULT_ACCEPTED
    until_answered(gcs, lambda: gcs.mav.autopilot_version_request_send(1, 1),
                   "AUTOPILOT_VERSION", from_vehicle)
    v = until_answered(
        gcs, lambda: gcs.mav.command_long_send(
            1, 1, mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 0, 1, 0, 0, 0, 0, 0, 0),
        "AUTOPILOT_VERSION", from_vehicle)
    assert v.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    # MAVProxy's first try at the parameters: MAVLink FTP, OpenFileRO of @PARAM/param.pck.
    path = b"@PARAM/param.pck"
    req = list(struct.pack("<HBBBBBBI", 41, 3, 4, len(path), 0, 0, 0, 0) + path)
    req += [0] * (251 - len(req))
    nak = until_answered(gcs, lambda: gcs.mav.file_transfer_protocol_send(0, 1, 1, req),
                         "FILE_TRANSFER_PROTOCOL", from_vehicle)
    seq, session, opcode, size, req_opcode = struct.unpack("<HBBBB", bytes(nak.payload[:6]))
    assert (seq, session, opcode, size, req_opcode, nak.payload[12]) == (42, 3, 129, 1, 4, 10)
