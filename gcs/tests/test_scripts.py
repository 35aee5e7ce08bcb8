"""The ground-station scripts as a user runs them."""

import subprocess
import sys

from conftest import GCS_DIR, ROOT


def run(*args, timeout=120):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=timeout,
                          cwd=GCS_DIR)


def test_params_script(sitl):
    r = run("params.py", "--connect", sitl.url, "set", "MPC_R_OVER_Q", "4")
    assert r.returncode == 0, r.stderr
    r = run("params.py", "--connect", sitl.url, "get", "MPC_R_OVER_Q", "FG_LEN_SCALE")
    assert r.returncode == 0 and "MPC_R_OVER_Q     4" in r.stdout, r.stdout + r.stderr
    r = run("params.py", "--connect", sitl.url, "set", "MPC_DT", "-1")
    assert r.returncode == 2 and "MPC_DT" in r.stderr, r.stderr


def test_fly_mission_then_plot_the_tlog(sitl, tmp_path):
    r = run("fly_mission.py", "--connect", sitl.url, str(ROOT / "config/missions/station-keep.toml"),
            "--watch", "200")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "reached item 1" in r.stdout and "station-keeping over 200 s" in r.stdout, r.stdout
    sitl.close()
    png = tmp_path / "track.png"
    r = run("plot_tlog.py", str(sitl.vehicle_tlog), "--out", str(png))
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_station_keep_script(sitl):
    r = run("station_keep.py", "--connect", sitl.url, "--model", "0.6", "0.5", "--periods", "1",
            "--arm")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "orbit over 1 gyre periods" in r.stdout, r.stdout
