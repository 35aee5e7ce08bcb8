"""MAVLink 2 signing on the guidance's link, with pymavlink as the ground station: the right key
works and the guidance's frames carry good signatures; unsigned writes are refused; a wrong key
and a replayed frame are dropped, also after the guidance restarts (its timestamps persist)."""

import os
import re

import pytest

import fgcs
from conftest import Sitl

KEY = bytes(range(32))
WRONG = bytes(32 - i for i in range(32))
# The guidance drops what it cannot authenticate without a word, so a request with a wrong
# key (or a replay) simply goes unanswered for this long.
SILENCE_S = 3.0


@pytest.fixture
def signed(tmp_path):
    key_file = tmp_path / "flowguide.key"
    key_file.write_text(KEY.hex() + "\n")
    os.chmod(key_file, 0o600)
    # The bundled vehicle does not sign here: the guidance follows it as an autopilot that
    # cannot sign (test_vehicle_signing.py signs both).
    s = Sitl(tmp_path, extra_config=f'[guidance.signing]\nkey_file = "{key_file}"\n'
                                    'accept_unsigned_vehicle = true\n')
    yield s
    s.close()


def connect(sitl, key, link_id):
    """A ground station; with `key`, it signs everything and accepts unsigned frames from the
    (unsigned) vehicle."""
    m = fgcs.connect(sitl.url)
    if key is not None:
        m.setup_signing(key, sign_outgoing=True, allow_unsigned_callback=lambda mav, msg_id: True,
                        link_id=link_id)
    return m


def signing_line(sitl):
    """The guidance's closing signing counts (after stop_guidance)."""
    text = (sitl.tmp / "guidance.log").read_text()
    lines = re.findall(r"signing: (\d+) sent signed, (\d+) accepted, (\d+) unsigned \((\d+) "
                       r"writes refused\), (\d+) bad signatures, (\d+) replays", text)
    assert lines, text[-2000:]
    keys = ("signed_out", "accepted", "unsigned", "unsigned_refused", "bad_signature", "replayed")
    return dict(zip(keys, map(int, lines[-1])))


def one_waypoint():
    return [fgcs.item_wire(0, {"command": "waypoint", "model": [0.5, 0.5]}, 100.0)]


def test_right_key_works_and_the_guidance_signs(signed):
    m = connect(signed, KEY, link_id=1)
    hb = fgcs.wait(m, "HEARTBEAT", fgcs.from_guidance, what="a guidance heartbeat")
    assert hb.get_signed(), "the guidance's heartbeat carries a good signature"
    assert fgcs.param_set(m, "MPC_R_OVER_Q", 3.5) == (3.5, None)
    assert fgcs.upload(m, one_waypoint()) == fgcs.mav.MAV_MISSION_ACCEPTED
    m.close()
    signed.stop_guidance()
    c = signing_line(signed)
    assert c["signed_out"] > 0 and c["accepted"] > 0
    assert c["bad_signature"] == 0 and c["replayed"] == 0 and c["unsigned_refused"] == 0


def test_unsigned_writes_are_refused(signed):
    m = connect(signed, None, link_id=None)
    old = fgcs.param_get(m, "MPC_R_OVER_Q")  # reads are answered
    value, _ = fgcs.param_set(m, "MPC_R_OVER_Q", old + 1.0)
    assert value == old, "refused: the answer is the unchanged value"
    assert fgcs.upload(m, one_waypoint()) == fgcs.mav.MAV_MISSION_DENIED
    m.close()
    signed.stop_guidance()
    assert signing_line(signed)["unsigned_refused"] >= 2


def test_a_wrong_key_is_dropped(signed):
    bad = connect(signed, WRONG, link_id=2)
    hb = fgcs.wait(bad, "HEARTBEAT", fgcs.from_guidance, what="a guidance heartbeat")
    assert not hb.get_signed(), "the guidance's signature does not check with the wrong key"
    with pytest.raises(fgcs.GcsError):
        fgcs.param_set(bad, "MPC_R_OVER_Q", 7.0, timeout=SILENCE_S / 3)
    with pytest.raises(fgcs.GcsError):
        fgcs.upload(bad, one_waypoint())
    bad.close()
    good = connect(signed, KEY, link_id=3)
    assert fgcs.param_get(good, "MPC_R_OVER_Q") == 2.0, "the config's value, unchanged"
    good.close()
    signed.stop_guidance()
    assert signing_line(signed)["bad_signature"] >= 2


def test_a_replayed_frame_is_refused_also_after_a_restart(signed):
    m = connect(signed, KEY, link_id=4)
    captured = m.mav.param_set_encode(m.target_system, fgcs.GUIDANCE, b"MPC_R_OVER_Q", 5.0,
                                      fgcs.mav.MAV_PARAM_TYPE_REAL32).pack(m.mav)
    m.write(captured)
    fgcs.wait(m, "PARAM_VALUE", lambda p: fgcs.from_guidance(p) and p.param_value == 5.0,
              what="the captured write taking effect")
    assert fgcs.param_set(m, "MPC_R_OVER_Q", 6.0)[0] == 6.0
    m.write(captured)
    with pytest.raises(fgcs.GcsError):
        fgcs.wait(m, "PARAM_VALUE", lambda p: fgcs.from_guidance(p) and p.param_value == 5.0,
                  timeout=SILENCE_S, what="an answer to the replay")
    assert fgcs.param_get(m, "MPC_R_OVER_Q") == 6.0
    m.close()
    signed.stop_guidance()
    assert signing_line(signed)["replayed"] >= 1
    # The restarted guidance remembers the stream's last timestamp.
    signed.start_guidance()
    m = connect(signed, KEY, link_id=5)
    m.write(captured)
    with pytest.raises(fgcs.GcsError):
        fgcs.wait(m, "PARAM_VALUE", lambda p: fgcs.from_guidance(p) and p.param_value == 5.0,
                  timeout=SILENCE_S, what="an answer to the replay")
    assert fgcs.param_get(m, "MPC_R_OVER_Q") == 6.0, "the persisted value, not the replay's"
    m.close()
    signed.stop_guidance()
    assert signing_line(signed)["replayed"] >= 1


def test_the_scripts_sign_with_a_key_file(signed, tmp_path):
    import subprocess
    import sys
    from conftest import GCS_DIR

    def params(*args):
        return subprocess.run([sys.executable, "params.py", "--connect", signed.url, *args],
                              capture_output=True, text=True, timeout=120, cwd=GCS_DIR)

    r = params("set", "MPC_R_OVER_Q", "4")
    assert r.returncode == 2 and "stays 2" in r.stderr, r.stdout + r.stderr
    r = params("--key-file", str(tmp_path / "flowguide.key"), "set", "MPC_R_OVER_Q", "4")
    assert r.returncode == 0 and "MPC_R_OVER_Q = 4" in r.stdout, r.stdout + r.stderr
    bad = tmp_path / "bad.key"
    bad.write_text("not a key\n")
    r = params("--key-file", str(bad), "get", "MPC_R_OVER_Q")
    assert r.returncode == 1 and "64 hexadecimal" in r.stderr and "not a key" not in r.stderr, \
        r.stderr
