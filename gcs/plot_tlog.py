#!/usr/bin/env python3
"""Plot a flowguide tlog: the track over the current, coloured by energy, and energy over time.

  plot_tlog.py VEHICLE.tlog [--out FILE.png] [--len-scale L] [--time-scale T]

Reads the vehicle's LOCAL_POSITION_NED and NAMED_VALUE_FLOAT ENERGY / FLOW_N / FLOW_E. The
current is drawn from the double gyre (the paper's A = 0.1, eps = 0.25, omega = 2 pi / 10) at
the last logged time, scaled by L (m per model unit) and T (s per model time unit).
"""

import argparse
import math
import os
import sys

os.environ.setdefault("MAVLINK20", "1")
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from pymavlink import mavutil  # noqa: E402


def gyre(x, y, t, a=0.1, eps=0.25, omega=2 * math.pi / 10):
    s = eps * np.sin(omega * t)
    f = s * x * x + (1 - 2 * s) * x
    dfdx = 2 * s * x + (1 - 2 * s)
    u = -math.pi * a * np.sin(math.pi * f) * np.cos(math.pi * y)
    v = math.pi * a * np.cos(math.pi * f) * np.sin(math.pi * y) * dfdx
    return u, v


def read(path):
    log = mavutil.mavlink_connection(path)
    pos, energy = [], []
    while True:
        msg = log.recv_match(type=["LOCAL_POSITION_NED", "NAMED_VALUE_FLOAT"])
        if msg is None:
            break
        if msg.get_srcComponent() != 1:
            continue
        if msg.get_type() == "LOCAL_POSITION_NED":
            pos.append((msg.time_boot_ms / 1000, msg.x, msg.y))
        elif msg.name == "ENERGY":
            energy.append((msg.time_boot_ms / 1000, msg.value))
    return np.array(pos), np.array(energy)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("tlog")
    ap.add_argument("--out", default=None)
    ap.add_argument("--len-scale", type=float, default=100.0)
    ap.add_argument("--time-scale", type=float, default=80.0)
    a = ap.parse_args(argv)
    pos, energy = read(a.tlog)
    if len(pos) < 2 or len(energy) < 2:
        print(f"error: {a.tlog} holds no vehicle track", file=sys.stderr)
        return 1
    out = a.out or os.path.splitext(a.tlog)[0] + ".png"
    L, T = a.len_scale, a.time_scale
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(14, 5), gridspec_kw={"width_ratios": [2, 1]})
    gx, gy = np.meshgrid(np.linspace(0, 2, 41), np.linspace(0, 1, 21))
    u, v = gyre(gx, gy, pos[-1, 0] / T)
    ax.quiver(gx * L, gy * L, u, v, color="0.7")
    rate = np.interp(pos[:, 0], energy[:, 0], np.gradient(energy[:, 1], energy[:, 0]))
    sc = ax.scatter(pos[:, 2], pos[:, 1], c=rate, s=3, cmap="viridis")
    fig.colorbar(sc, ax=ax, label="|u|^2 (energy rate, model units)")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_aspect("equal")
    ax.set_title(f"track over the current (flow at {pos[-1, 0]:.0f} s)")
    ax2.plot(energy[:, 0], energy[:, 1])
    ax2.set_xlabel("vehicle time (s)")
    ax2.set_ylabel("energy (model units)")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
