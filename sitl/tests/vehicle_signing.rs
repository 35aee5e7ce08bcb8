//! A vehicle with a signing key: a stranger without the key changes nothing. Every
//! state-changing message the vehicle handles, sent unsigned, signed with a wrong key and
//! replayed, to components 0, 1 and 191, is refused and counted on its link, and the mission,
//! mode, arming and parameters stay as they were; the same messages signed with the key are
//! obeyed, and everything the vehicle sends is signed. SETUP_SIGNING sets the key over a link
//! only when allowed, and the key persists across a restart.

mod common;

use std::time::{Duration, Instant};

use common::{quiet_config, Client, Vehicle, WAIT};
use flowguide_mavlink::codec::Frame;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::command_long;
use flowguide_mavlink::signing::{sign, timestamp_from_unix_us, Key, SigningState, Verdict};
use flowguide_mavlink::MavMessage;
use flowguide_mission::WireItem;
use flowguide_vehicle::signing::SigningOptions;
use flowguide_vehicle::store::MissionStore;
use flowguide_vehicle::RunOptions;

const KEY: [u8; 32] = [0x5a; 32];
const WRONG: [u8; 32] = [0xa5; 32];
/// The link id the test's ground station signs with.
const LINK_ID: u8 = 1;
/// How often a request that got no answer is sent again.
const RESEND: Duration = Duration::from_millis(500);

fn now_ts() -> u64 {
    timestamp_from_unix_us(flowguide_io::clock::unix_us())
}

/// The test's ground station (255, 190) on the vehicle's GCS link.
struct Gcs {
    c: Client,
    /// The signing timestamp of its next frame.
    ts: u64,
}

impl Gcs {
    fn bytes(&mut self, msg: &MavMessage, key: Option<&[u8; 32]>, ts: u64) -> Vec<u8> {
        let mut b = self.c.id.frame(msg);
        if let Some(k) = key {
            assert!(sign(&mut b, &Key::new(*k), LINK_ID, ts));
        }
        b
    }

    fn send_bytes(&mut self, b: &[u8]) {
        let peer = self.c.peer.expect("the vehicle has been heard");
        self.c.sock.send_to(b, peer).unwrap();
    }

    /// Sends `msg` signed with the key, a fresh timestamp.
    fn signed(&mut self, msg: &MavMessage) {
        self.ts = self.ts.max(now_ts()) + 1;
        let b = self.bytes(msg, Some(&KEY), self.ts);
        self.send_bytes(&b);
    }

    /// Sends `msg` signed until a frame satisfying `want` comes (a lost datagram is sent again).
    fn ask(&mut self, msg: &MavMessage, mut want: impl FnMut(&Frame) -> bool) -> Frame {
        let end = Instant::now() + WAIT;
        while Instant::now() < end {
            self.signed(msg);
            if let Some(f) = self.c.wait(RESEND, &mut want) {
                return f;
            }
        }
        panic!("no answer to {msg:?}");
    }

    fn heartbeat(&mut self) -> HEARTBEAT_DATA {
        let f = self
            .c
            .wait(WAIT, |f| {
                matches!(f.msg, MavMessage::HEARTBEAT(_)) && f.comp() == 1
            })
            .expect("a vehicle heartbeat");
        match f.msg {
            MavMessage::HEARTBEAT(h) => h,
            _ => unreachable!(),
        }
    }

    /// The vehicle's mission count (home included).
    fn mission_count(&mut self) -> u16 {
        let req = MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            ..Default::default()
        });
        match self
            .ask(&req, |f| matches!(f.msg, MavMessage::MISSION_COUNT(_)))
            .msg
        {
            MavMessage::MISSION_COUNT(c) => c.count,
            _ => unreachable!(),
        }
    }

    fn wp_speed(&mut self) -> f32 {
        let req = MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            target_system: 1,
            target_component: 1,
            param_id: "WP_SPEED".into(),
            param_index: -1,
        });
        match self
            .ask(&req, |f| matches!(&f.msg, MavMessage::PARAM_VALUE(v) if flowguide_mavlink::out::text_of(&v.param_id[..]) == "WP_SPEED"))
            .msg
        {
            MavMessage::PARAM_VALUE(v) => v.param_value,
            _ => unreachable!(),
        }
    }
}

fn cmd(comp: u8, c: MavCmd, p: [f32; 7]) -> MavMessage {
    command_long((1, comp), c, p)
}

/// Every state-changing message the vehicle handles, addressed to (1, `comp`).
#[allow(deprecated)] // MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, as ground stations send it.
fn writes(comp: u8) -> Vec<MavMessage> {
    use MavCmd::*;
    let custom = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as f32;
    let (lat, lon) = (-353_632_610, 1_491_652_300);
    vec![
        cmd(comp, MAV_CMD_DO_SET_MODE, [custom, 15., 0., 0., 0., 0., 0.]),
        cmd(
            comp,
            MAV_CMD_COMPONENT_ARM_DISARM,
            [1., 0., 0., 0., 0., 0., 0.],
        ),
        cmd(comp, MAV_CMD_MISSION_START, [0.; 7]),
        cmd(comp, MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.; 7]),
        cmd(
            comp,
            MAV_CMD_DO_CHANGE_SPEED,
            [1., 0.05, 0., 0., 0., 0., 0.],
        ),
        cmd(comp, MAV_CMD_DO_SET_MISSION_CURRENT, [0.; 7]),
        cmd(comp, MAV_CMD_DO_SET_HOME, [1., 0., 0., 0., 0., 0., 0.]),
        cmd(
            comp,
            MAV_CMD_SET_MESSAGE_INTERVAL,
            [33., 1e5, 0., 0., 0., 0., 0.],
        ),
        MavMessage::COMMAND_INT(COMMAND_INT_DATA {
            target_system: 1,
            target_component: comp,
            command: MAV_CMD_DO_REPOSITION,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            param1: -1.0,
            param2: 1.0,
            x: lat,
            y: lon,
            ..Default::default()
        }),
        MavMessage::SET_MODE(SET_MODE_DATA {
            custom_mode: 15,
            target_system: 1,
            ..Default::default()
        }),
        MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: 1,
            target_system: 1,
            target_component: comp,
            ..Default::default()
        }),
        MavMessage::MISSION_WRITE_PARTIAL_LIST(MISSION_WRITE_PARTIAL_LIST_DATA {
            start_index: 1,
            end_index: 1,
            target_system: 1,
            target_component: comp,
            ..Default::default()
        }),
        MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
            target_system: 1,
            target_component: comp,
            ..Default::default()
        }),
        MavMessage::MISSION_SET_CURRENT(MISSION_SET_CURRENT_DATA {
            seq: 0,
            target_system: 1,
            target_component: comp,
        }),
        MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            target_system: 1,
            target_component: comp,
            current: 2,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            command: MAV_CMD_NAV_WAYPOINT,
            x: lat,
            y: lon,
            ..Default::default()
        }),
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: 0.01,
            target_system: 1,
            target_component: comp,
            param_id: "WP_SPEED".into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }),
        MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
            req_message_rate: 10,
            target_system: 1,
            target_component: comp,
            start_stop: 1,
            ..Default::default()
        }),
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            vx: 1.0,
            vy: 1.0,
            target_system: 1,
            target_component: comp,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            type_mask: PositionTargetTypemask::from_bits_truncate(0x0DC7),
            ..Default::default()
        }),
        MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
            lat_int: lat,
            lon_int: lon,
            target_system: 1,
            target_component: comp,
            coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            type_mask: PositionTargetTypemask::from_bits_truncate(0x0DF8),
            ..Default::default()
        }),
        MavMessage::SETUP_SIGNING(SETUP_SIGNING_DATA {
            target_system: 1,
            target_component: comp,
            secret_key: WRONG,
            initial_timestamp: 0,
        }),
    ]
}

/// A signing vehicle holding a one-waypoint mission, and a ground station that has heard it.
#[allow(deprecated)] // MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, as ground stations send it.
fn start(dir: &std::path::Path, allow_setup: bool) -> (Vehicle, Gcs) {
    let cfg = quiet_config();
    let (lat, lon) = cfg.frames.model_to_global([1.0, 0.5]);
    MissionStore::open(dir)
        .save(&[WireItem {
            command: MavCmd::MAV_CMD_NAV_WAYPOINT as u16,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT as u8,
            params: [0.0; 4],
            x: (lat * 1e7).round() as i32,
            y: (lon * 1e7).round() as i32,
            z: 0.0,
            autocontinue: 1,
        }])
        .unwrap();
    let options = RunOptions {
        state_dir: Some(dir.to_path_buf()),
        signing: SigningOptions {
            key: Some(Key::new(KEY)),
            allow_setup,
        },
        ..Default::default()
    };
    let c = Client::listen(255, 190);
    let v = Vehicle::start_with(cfg, &[c.port()], None, options);
    let mut g = Gcs { c, ts: 0 };
    g.heartbeat();
    (v, g)
}

#[test]
fn a_stranger_without_the_key_changes_nothing_and_every_refusal_is_counted() {
    let dir = tempfile::tempdir().unwrap();
    let (v, mut g) = start(dir.path(), false);
    // Everything the vehicle sends is signed with the key.
    let f =
        g.c.wait(WAIT, |f| matches!(f.msg, MavMessage::HEARTBEAT(_)))
            .unwrap();
    let mut check = SigningState::default();
    assert_eq!(
        check.check(&f.raw, 1, 1, &Key::new(KEY)),
        Verdict::Accepted,
        "the vehicle's heartbeat is signed with its key"
    );
    let before = g.heartbeat();
    let (count0, speed0) = (g.mission_count(), g.wp_speed());
    assert_eq!(count0, 2, "home and the stored waypoint");
    // The stream's last accepted timestamp is now `g.ts`: frames signed with an older one are
    // replays.
    let replay_ts = g.ts - 1_000;
    let (mut unsigned, mut wrong, mut replayed) = (0, 0, 0);
    for comp in [0, 1, 191] {
        for (k, m) in writes(comp).iter().enumerate() {
            let b = g.bytes(m, None, 0);
            g.send_bytes(&b);
            unsigned += 1;
            let b = g.bytes(m, Some(&WRONG), g.ts + 1 + k as u64);
            g.send_bytes(&b);
            wrong += 1;
            let b = g.bytes(m, Some(&KEY), replay_ts + k as u64);
            g.send_bytes(&b);
            replayed += 1;
        }
    }
    // A signed request answered after them: the vehicle has handled all of them (one link,
    // handled in order).
    assert_eq!(g.mission_count(), count0, "the mission is unmoved");
    assert_eq!(g.wp_speed(), speed0);
    let after = g.heartbeat();
    assert_eq!(
        (after.custom_mode, after.base_mode),
        (before.custom_mode, before.base_mode),
        "mode and arming unmoved"
    );
    // The same messages signed with the key are obeyed: a mode, a parameter, the mission.
    let custom = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as f32;
    let set_guided = cmd(
        1,
        MavCmd::MAV_CMD_DO_SET_MODE,
        [custom, 15., 0., 0., 0., 0., 0.],
    );
    let ack = g.ask(&set_guided, |f| matches!(f.msg, MavMessage::COMMAND_ACK(_)));
    assert!(
        matches!(ack.msg, MavMessage::COMMAND_ACK(a) if a.result == MavResult::MAV_RESULT_ACCEPTED)
    );
    let arm = cmd(
        1,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1., 0., 0., 0., 0., 0., 0.],
    );
    let ack = g.ask(&arm, |f| matches!(&f.msg, MavMessage::COMMAND_ACK(a) if a.command == MavCmd::MAV_CMD_COMPONENT_ARM_DISARM));
    assert!(
        matches!(ack.msg, MavMessage::COMMAND_ACK(a) if a.result == MavResult::MAV_RESULT_ACCEPTED)
    );
    let hb = g.heartbeat();
    assert_eq!(hb.custom_mode, 15);
    assert!(hb
        .base_mode
        .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
    let set = &writes(1)[15];
    assert!(matches!(set, MavMessage::PARAM_SET(_)));
    g.ask(
        set,
        |f| matches!(&f.msg, MavMessage::PARAM_VALUE(v) if (v.param_value - 0.01).abs() < 1e-6),
    );
    let clear = &writes(1)[12];
    g.ask(clear, |f| matches!(f.msg, MavMessage::MISSION_ACK(_)));
    assert_eq!(g.mission_count(), 1, "cleared: home only");
    let report = v.stop();
    let link = &report.signing[0];
    assert_eq!(link.unsigned_refused, unsigned);
    assert_eq!(link.bad_signature, wrong);
    assert_eq!(link.replayed, replayed);
    assert_eq!((link.setup_accepted, link.setup_refused), (0, 0));
    assert!(link.accepted >= 8 && link.signed_out > 0, "{link:?}");
}

#[test]
fn setup_signing_sets_the_key_over_a_link_only_when_allowed_and_it_persists() {
    // Refused when not allowed, even signed with the key.
    let dir = tempfile::tempdir().unwrap();
    let (v, mut g) = start(dir.path(), false);
    let setup = |key: [u8; 32]| {
        MavMessage::SETUP_SIGNING(SETUP_SIGNING_DATA {
            target_system: 1,
            target_component: 1,
            secret_key: key,
            initial_timestamp: now_ts(),
        })
    };
    g.ask(&setup(WRONG), |f| {
        matches!(&f.msg, MavMessage::STATUSTEXT(t) if flowguide_mavlink::out::text_of(&t.text[..]).contains("SETUP_SIGNING refused"))
    });
    let report = v.stop();
    assert!(report.signing[0].setup_refused >= 1);
    assert_eq!(report.signing[0].setup_accepted, 0);

    // Allowed: a new key set over the signed link (signed with the current key) is in force at
    // once and after a restart.
    let dir = tempfile::tempdir().unwrap();
    let (v, mut g) = start(dir.path(), true);
    const NEW: [u8; 32] = [0x33; 32];
    g.signed(&setup(NEW));
    let new_key = Key::new(NEW);
    let mut check = SigningState::default();
    g.c.wait(WAIT, |f| {
        f.comp() == 1 && check.check(&f.raw, 1, 1, &new_key) == Verdict::Accepted
    })
    .expect("the vehicle signs with the new key");
    let report = v.stop();
    assert_eq!(report.signing[0].setup_accepted, 1);
    let options = RunOptions {
        state_dir: Some(dir.path().to_path_buf()),
        signing: SigningOptions {
            key: Some(Key::new(KEY)),
            allow_setup: true,
        },
        ..Default::default()
    };
    let c = Client::listen(255, 190);
    let v = Vehicle::start_with(quiet_config(), &[c.port()], None, options);
    let mut c = c;
    let mut check = SigningState::default();
    c.wait(WAIT, |f| {
        f.comp() == 1 && check.check(&f.raw, 1, 1, &new_key) == Verdict::Accepted
    })
    .expect("after a restart the stored key is in force, over key_file's");
    drop(v);
}
