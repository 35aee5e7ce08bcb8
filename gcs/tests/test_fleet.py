"""Several vehicles: one `flowguide-sitl --vehicles 2` process (system ids 1 and 2, ports
shifted by one per vehicle) and one `flowguide guide` process with a `--vehicle` link each.
Each vehicle is seen with its own id, is guided by its own guidance (MPC solves reported from
that system id), and each guidance keeps its own parameters."""

import signal
import subprocess

import pytest

import fgcs
from conftest import GUIDE, SITL, TEST_CONFIG, free_port


def port_pair():
    """Two consecutive free UDP ports (the second vehicle's link is the first's port + 1)."""
    for _ in range(50):
        p = free_port()
        try:
            import socket
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                s.bind(("127.0.0.1", p + 1))
            return p
        except OSError:
            continue
    raise RuntimeError("no two consecutive free ports")


@pytest.fixture
def fleet(tmp_path):
    cfg = tmp_path / "fleet.toml"
    cfg.write_text(TEST_CONFIG.format(speedup=100))
    gcs0, comp0 = port_pair(), port_pair()
    procs = [
        subprocess.Popen([str(SITL), "--config", str(cfg), "--vehicles", "2", "--gcs",
                          f"udpout:127.0.0.1:{gcs0}", "--companion", f"udpin:127.0.0.1:{comp0}"],
                         stderr=open(tmp_path / "vehicle.log", "w")),
        subprocess.Popen([str(GUIDE), "guide", "--config", str(cfg), "--state-dir",
                          str(tmp_path / "state"), "--vehicle", f"udpout:127.0.0.1:{comp0}",
                          "--vehicle", f"udpout:127.0.0.1:{comp0 + 1}"],
                         stderr=open(tmp_path / "guidance.log", "w")),
    ]
    yield [f"udpin:127.0.0.1:{gcs0 + i}" for i in range(2)], tmp_path
    for p in procs:
        p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()


def test_two_vehicles_each_guided_by_its_own_guidance(fleet):
    urls, tmp = fleet
    ms = [fgcs.connect(u) for u in urls]
    assert [m.target_system for m in ms] == [1, 2]
    for sys_id, m in zip((1, 2), ms):
        hb = fgcs.wait(m, "HEARTBEAT", fgcs.from_guidance, what="a guidance heartbeat")
        assert hb.get_srcSystem() == sys_id
    # Separate parameters: a change on guidance 2 leaves guidance 1 alone.
    assert fgcs.param_set(ms[1], "MPC_R_OVER_Q", 3.0)[0] == 3.0
    assert fgcs.param_get(ms[0], "MPC_R_OVER_Q") == 2.0
    for m in ms:
        fgcs.set_guided_and_arm(m)
        assert fgcs.command_long(m, fgcs.GUIDANCE, fgcs.mav.MAV_CMD_DO_REPOSITION, -1, 0, 0,
                                 float("nan"), -35.3628, 149.1657, 0) \
            == fgcs.mav.MAV_RESULT_ACCEPTED
    for sys_id, m in zip((1, 2), ms):
        nv = fgcs.wait(m, "NAMED_VALUE_FLOAT", lambda v: v.name == "MPC_MS"
                       and fgcs.from_guidance(v), timeout=20, what=f"an MPC solve for {sys_id}")
        assert nv.get_srcSystem() == sys_id
    for m in ms:
        m.close()
    assert (tmp / "state" / "sys1").is_dir() and (tmp / "state" / "sys2").is_dir()
