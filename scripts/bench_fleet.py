#!/usr/bin/env python3
"""Driver of scripts/bench-fleet (see there). Prints a table: vehicles, solves, missed
deadlines, the largest solve time, guidance CPU (% of one core) in all and per vehicle, the
vehicle process's CPU, and the speedup the vehicles achieved (their mean vehicle time over the
whole run's wall time, set-up included: below the asked speedup when the vehicle process
cannot keep up)."""
import argparse
import math
import os
import re
import resource
import signal
import socket
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "gcs"))
os.environ["MAVLINK20"] = "1"
import fgcs  # noqa: E402

BIN = ROOT / "target" / "release"
EARTH_RADIUS_M = 6378137.0
# config/sitl.toml: the README mission's station and frames.
STATION = (0.5, 0.5)
LEN_M, TIME_S = 100.0, 80.0
LAT0, LON0 = -35.363261, 149.165230


def free_ports(n):
    """A run of n consecutive free UDP ports below the ephemeral range (so that no process's
    ephemeral port lands in it later)."""
    lo = int(Path("/proc/sys/net/ipv4/ip_local_port_range").read_text().split()[0])
    for base in range(max(1024, lo - 12000), lo - n, 257):
        socks = []
        try:
            for p in range(base, base + n):
                t = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                socks.append(t)
                t.bind(("127.0.0.1", p))
            return base
        except OSError:
            continue
        finally:
            for t in socks:
                t.close()
    raise RuntimeError("no run of free ports")


def cpu_s(pid):
    """utime + stime of a live process (s)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def open_gcs(url):
    """A ground-station socket, bound before the vehicles start (so that no process's
    ephemeral port takes it)."""
    return fgcs.mavutil.mavlink_connection(url, source_system=255, source_component=190)


def set_station(m, sys_id, timeout=60.0):
    """Waits for the vehicle's and its guidance's heartbeats, arms, sets the station."""
    seen, deadline = set(), time.time() + timeout
    while seen != {fgcs.AUTOPILOT, fgcs.GUIDANCE}:
        if time.time() > deadline:
            raise fgcs.GcsError(f"vehicle {sys_id}: heartbeats seen only from {seen}")
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
        if hb is not None and hb.get_srcSystem() == sys_id:
            seen.add(hb.get_srcComponent())
    m.target_system, m.target_component = sys_id, fgcs.AUTOPILOT
    fgcs.set_guided_and_arm(m, timeout=30)
    north, east = STATION[1] * LEN_M, STATION[0] * LEN_M
    lat = LAT0 + math.degrees(north / EARTH_RADIUS_M)
    lon = LON0 + math.degrees(east / (EARTH_RADIUS_M * math.cos(math.radians(LAT0))))
    for _ in range(5):
        m.mav.command_int_send(sys_id, fgcs.GUIDANCE, fgcs.mav.MAV_FRAME_GLOBAL,
                               fgcs.mav.MAV_CMD_DO_REPOSITION, 0, 0, -1, 0, 0, float("nan"),
                               round(lat * 1e7), round(lon * 1e7), 0.0)
        try:
            ack = fgcs.wait(m, "COMMAND_ACK", lambda k: k.command == fgcs.mav.MAV_CMD_DO_REPOSITION
                            and fgcs.from_guidance(k), timeout=3)
            if ack.result == fgcs.mav.MAV_RESULT_ACCEPTED:
                return m
        except fgcs.GcsError:
            continue
    raise fgcs.GcsError(f"vehicle {sys_id}: DO_REPOSITION not accepted")


def one(k, speedup, dt_s, wall_s, tmp):
    cfg = tmp / f"fleet{k}.toml"
    base = (ROOT / "config" / "sitl.toml").read_text()
    base = base.replace("speedup = 100.0", f"speedup = {speedup}")
    cfg.write_text(base.replace("[mpc]\n", f"[mpc]\ndt = {dt_s / TIME_S}\n", 1))
    gcs0 = free_ports(2 * k)
    comp0 = gcs0 + k
    conns = [open_gcs(f"udpin:127.0.0.1:{gcs0 + i}") for i in range(k)]
    vlog = tmp / f"fleet{k}.log"
    log = open(vlog, "w")
    started = time.time()
    veh = subprocess.Popen([str(BIN / "flowguide-sitl"), "--config", str(cfg), "--vehicles", str(k),
                            "--gcs", f"udpout:127.0.0.1:{gcs0}", "--companion",
                            f"udpin:127.0.0.1:{comp0}"], stderr=log)
    guide_args = [str(BIN / "flowguide"), "guide", "--config", str(cfg), "--state-dir",
                  str(tmp / f"state{k}")]
    for i in range(k):
        guide_args += ["--vehicle", f"{i + 1}@udpout:127.0.0.1:{comp0 + i}"]
    gerr = tmp / f"guide{k}.log"
    gui = subprocess.Popen(guide_args, stderr=open(gerr, "w"))
    try:
        with ThreadPoolExecutor(max_workers=16) as ex:
            list(ex.map(lambda i: set_station(conns[i], i + 1), range(k)))
        c0, t0 = cpu_s(gui.pid), time.time()
        v0 = cpu_s(veh.pid)
        time.sleep(wall_s)
        c1, t1, v1 = cpu_s(gui.pid), time.time(), cpu_s(veh.pid)
    finally:
        gui.send_signal(signal.SIGINT)
        gui.wait(timeout=30)
        veh.send_signal(signal.SIGINT)
        veh.wait(timeout=30)
        lifetime = time.time() - started
        for m in conns:
            m.close()
    text = gerr.read_text()
    rows = re.findall(r"stopped: (\d+) solves, (\d+) missed deadlines, (\d+) fallbacks, max solve "
                      r"([\d.]+) ms", text)
    solves = sum(int(r[0]) for r in rows)
    missed = sum(int(r[1]) for r in rows)
    max_ms = max(float(r[3]) for r in rows)
    taus = [float(t) for t in re.findall(r"stopped at ([\d.]+) s", vlog.read_text())]
    achieved = sum(taus) / len(taus) / lifetime if taus else float("nan")
    span = t1 - t0
    gcpu = 100 * (c1 - c0) / span
    vcpu = 100 * (v1 - v0) / span
    return dict(k=k, vehicles_reporting=len(rows), solves=solves, missed=missed, max_ms=max_ms,
                gcpu=gcpu, per=gcpu / k, vcpu=vcpu, span=span, achieved=achieved)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--counts", default="1,8,32")
    ap.add_argument("--speedup", type=float, default=1.0)
    ap.add_argument("--dt-s", type=float, default=10.0, help="MPC step in vehicle seconds")
    ap.add_argument("--wall-s", type=float, default=60.0)
    a = ap.parse_args()
    counts = [int(c) for c in a.counts.split(",")]
    print(f"fleet: MPC step {a.dt_s:g} s of vehicle time, speedup {a.speedup:g}, measured over "
          f"{a.wall_s:g} s of wall time after set-up; T_H = 7, R/Q = 5; {os.cpu_count()} cores\n")
    print("| vehicles | solves | missed deadlines | max solve (ms) | guidance CPU (% of a core) "
          "| per vehicle | vehicle process CPU | vehicle time / wall time |")
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as d:
        for k in counts:
            r = one(k, a.speedup, a.dt_s, a.wall_s, Path(d))
            print(f"| {r['k']} ({r['vehicles_reporting']} reported) | {r['solves']} | {r['missed']} | "
                  f"{r['max_ms']:.1f} | {r['gcpu']:.1f} | {r['per']:.2f} | {r['vcpu']:.1f} | "
                  f"{r['achieved']:.1f} |",
                  flush=True)


if __name__ == "__main__":
    main()
