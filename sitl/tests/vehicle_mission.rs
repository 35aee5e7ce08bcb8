//! The vehicle keeps the mission as ArduPilot does (component 1): uploads requested with the
//! legacy MISSION_REQUEST, item 0 = home, MISSION_ITEM and MISSION_ITEM_INT both taken,
//! downloads in either form, the plan id in MISSION_COUNT / MISSION_ACK / MISSION_CURRENT, and
//! every bad input answered with its MAV_MISSION code while the stored mission stays as it was.
//! Driven without sockets ([`common::bench`]).

#![allow(deprecated)] // MISSION_ITEM and MISSION_REQUEST: what ArduPilot and DroneKit speak

mod common;

use common::bench::{texts, Bench, GCS};
use flowguide_config::Config;
use flowguide_core::flow::FlowField;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::MavMessage;
use flowguide_mission::WireItem;
use flowguide_vehicle::store::MissionStore;

use MavMissionResult::*;

fn bench() -> Bench {
    Bench::new(Config::default())
}

fn count(n: u16) -> MavMessage {
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: n,
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    })
}

/// An item at model point `p` (frame GLOBAL_RELATIVE_ALT_INT).
#[allow(deprecated)]
fn item_at(b: &Bench, seq: u16, cmd: MavCmd, p: [f64; 2]) -> MISSION_ITEM_INT_DATA {
    let (lat, lon) = b.cfg.frames.model_to_global(p);
    MISSION_ITEM_INT_DATA {
        seq,
        command: cmd,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        x: (lat * 1e7).round() as i32,
        y: (lon * 1e7).round() as i32,
        target_system: 1,
        target_component: 1,
        autocontinue: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        ..Default::default()
    }
}

/// Item 0 as MAVProxy saves it: home, frame GLOBAL, altitude above mean sea level.
fn home_placeholder(lat: f64, lon: f64, alt: f32) -> MISSION_ITEM_INT_DATA {
    MISSION_ITEM_INT_DATA {
        seq: 0,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        frame: MavFrame::MAV_FRAME_GLOBAL,
        x: (lat * 1e7).round() as i32,
        y: (lon * 1e7).round() as i32,
        z: alt,
        current: 1,
        autocontinue: 1,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    }
}

/// The README's mission the ArduPilot way: home, a waypoint, a loiter.
fn readme_mission(b: &Bench) -> Vec<MISSION_ITEM_INT_DATA> {
    vec![
        home_placeholder(-35.363261, 149.165230, 584.0),
        item_at(b, 1, MavCmd::MAV_CMD_NAV_WAYPOINT, [0.5, 0.5]),
        item_at(b, 2, MavCmd::MAV_CMD_NAV_LOITER_UNLIM, [0.5, 0.5]),
    ]
}

/// What the ground station hears of an upload: the seqs requested (with MISSION_REQUEST) and
/// the final MISSION_ACK.
fn upload(b: &mut Bench, items: &[MISSION_ITEM_INT_DATA]) -> (Vec<u16>, MISSION_ACK_DATA) {
    let mut requested = Vec::new();
    let mut out = b.gcs(count(items.len() as u16));
    loop {
        let mut next = None;
        for m in &out {
            match m {
                MavMessage::MISSION_REQUEST(r) => {
                    assert_eq!((r.target_system, r.target_component), GCS);
                    next = Some(r.seq);
                }
                MavMessage::MISSION_REQUEST_INT(_) => {
                    panic!("ArduPilot requests with MISSION_REQUEST")
                }
                MavMessage::MISSION_ACK(a) => return (requested, a.clone()),
                _ => {}
            }
        }
        let seq = next.expect("a request or an ACK");
        requested.push(seq);
        out = b.gcs(MavMessage::MISSION_ITEM_INT(items[seq as usize].clone()));
    }
}

/// The stored mission as a client downloads it (MISSION_REQUEST_INT), and its plan id.
fn download(b: &mut Bench) -> (Vec<MISSION_ITEM_INT_DATA>, u32) {
    let out = b.gcs(MavMessage::MISSION_REQUEST_LIST(
        MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        },
    ));
    let Some(MavMessage::MISSION_COUNT(c)) = out.into_iter().next() else {
        panic!("MISSION_COUNT");
    };
    let items = (0..c.count)
        .map(|seq| {
            let out = b.gcs(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq,
                target_system: 1,
                target_component: 1,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            }));
            match out.into_iter().next() {
                Some(MavMessage::MISSION_ITEM_INT(it)) => it,
                other => panic!("item {seq}: {other:?}"),
            }
        })
        .collect();
    (items, c.opaque_id)
}

fn mission_current(msgs: &[MavMessage]) -> Option<MISSION_CURRENT_DATA> {
    msgs.iter().find_map(|m| match m {
        MavMessage::MISSION_CURRENT(c) => Some(c.clone()),
        _ => None,
    })
}

fn wire(items: &[MISSION_ITEM_INT_DATA]) -> Vec<(u16, u8, i32, i32)> {
    items
        .iter()
        .map(|i| (i.command as u16, i.frame as u8, i.x, i.y))
        .collect()
}

#[test]
fn an_ardupilot_style_mission_goes_up_and_comes_back_with_home_at_0() {
    let mut b = bench();
    let items = readme_mission(&b);
    let (requested, ack) = upload(&mut b, &items);
    assert_eq!(requested, vec![0, 1, 2]);
    assert_eq!(ack.mavtype, MAV_MISSION_ACCEPTED);
    assert_eq!((ack.target_system, ack.target_component), GCS);
    assert_ne!(ack.opaque_id, 0, "the ACK carries the new plan id");
    let (got, id) = download(&mut b);
    assert_eq!(id, ack.opaque_id);
    assert_eq!(got.len(), 3, "home + 2");
    // Item 0 is home as the vehicle knows it (where it booted), not what was uploaded.
    let home = &got[0];
    let (lat, lon) = b.cfg.frames.model_to_global(b.cfg.scenario.start);
    assert_eq!(home.frame, MavFrame::MAV_FRAME_GLOBAL);
    assert_eq!(
        (home.x, home.y),
        ((lat * 1e7).round() as i32, (lon * 1e7).round() as i32)
    );
    assert!(
        home.z > 0.0,
        "home altitude above mean sea level: {}",
        home.z
    );
    assert_eq!(wire(&got[1..]), wire(&items[1..]), "items as uploaded");
    // MISSION_CURRENT: total excludes home, the plan id as mission_id, not started.
    let out = b.run_for(1.0);
    let cur = mission_current(&common::bench::on_link(&out, 0)).expect("MISSION_CURRENT streamed");
    assert_eq!((cur.total, cur.mission_id), (2, id));
    assert_eq!(cur.mission_state, MissionState::MISSION_STATE_NOT_STARTED);
}

#[test]
fn dronekit_uploads_with_mission_item_and_downloads_with_mission_request() {
    let mut b = bench();
    let cleared = b.gcs(MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
        target_system: 1,
        target_component: 0,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    }));
    assert!(matches!(&cleared[0], MavMessage::MISSION_ACK(a) if a.mavtype == MAV_MISSION_ACCEPTED));
    let items = readme_mission(&b);
    let mut out = b.gcs(count(3));
    for it in &items {
        let Some(MavMessage::MISSION_REQUEST(r)) = out.first() else {
            panic!("{out:?}");
        };
        assert_eq!(r.seq, it.seq);
        let legacy = MISSION_ITEM_DATA {
            param1: it.param1,
            param2: it.param2,
            param3: it.param3,
            param4: it.param4,
            x: it.x as f32 * 1e-7,
            y: it.y as f32 * 1e-7,
            z: it.z,
            seq: it.seq,
            command: it.command,
            target_system: 1,
            target_component: 0,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            current: 0,
            autocontinue: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        };
        out = b.gcs(MavMessage::MISSION_ITEM(legacy));
    }
    assert!(
        texts(&out).contains(&"Flight plan received".to_string()),
        "{out:?}"
    );
    assert_eq!(ack_of(&out), Some(MAV_MISSION_ACCEPTED));
    // Downloaded with the legacy request, item by item, as DroneKit does (no final ACK).
    let list = b.gcs(MavMessage::MISSION_REQUEST_LIST(
        MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 0,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        },
    ));
    assert!(matches!(&list[0], MavMessage::MISSION_COUNT(c) if c.count == 3));
    let out = b.gcs(MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
        seq: 1,
        target_system: 1,
        target_component: 0,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    }));
    let Some(MavMessage::MISSION_ITEM(it)) = out.first() else {
        panic!("{out:?}");
    };
    // Degrees as floats (to f32's precision, about 1e-5 degree).
    const F32_DEG_TOL: f64 = 2e-5;
    assert!((it.x as f64 - items[1].x as f64 * 1e-7).abs() < F32_DEG_TOL);
    assert!((it.y as f64 - items[1].y as f64 * 1e-7).abs() < F32_DEG_TOL);
}

/// The stored mission and its id, to compare before and after bad input.
fn stored(b: &mut Bench) -> (Vec<(u16, u8, i32, i32)>, u32) {
    let (items, id) = download(b);
    (wire(&items[1..]), id)
}

fn ack_of(out: &[MavMessage]) -> Option<MavMissionResult> {
    out.iter().find_map(|m| match m {
        MavMessage::MISSION_ACK(a) => Some(a.mavtype),
        _ => None,
    })
}

#[test]
fn bad_uploads_are_answered_with_their_code_and_leave_the_stored_mission_unchanged() {
    let mut b = bench();
    let good = readme_mission(&b);
    assert_eq!(upload(&mut b, &good).1.mavtype, MAV_MISSION_ACCEPTED);
    let before = stored(&mut b);

    // An item out of turn: INVALID_SEQUENCE, and the upload goes on.
    assert!(matches!(&b.gcs(count(3))[0], MavMessage::MISSION_REQUEST(r) if r.seq == 0));
    b.gcs(MavMessage::MISSION_ITEM_INT(good[0].clone()));
    let out = b.gcs(MavMessage::MISSION_ITEM_INT(good[2].clone()));
    assert_eq!(ack_of(&out), Some(MAV_MISSION_INVALID_SEQUENCE));
    let out = b.gcs(MavMessage::MISSION_ITEM_INT(good[1].clone()));
    assert!(
        matches!(&out[0], MavMessage::MISSION_REQUEST(r) if r.seq == 2),
        "{out:?}"
    );
    // ... then an item outside the flow domain ends it, with its code.
    let mut north = item_at(&b, 2, MavCmd::MAV_CMD_NAV_WAYPOINT, [0.5, 1.5]);
    north.seq = 2;
    let out = b.gcs(MavMessage::MISSION_ITEM_INT(north));
    assert_eq!(ack_of(&out), Some(MAV_MISSION_INVALID_PARAM5_X));
    assert_eq!(stored(&mut b), before);

    // Each bad second item, and what it is answered with.
    let mut nan_hold = item_at(&b, 1, MavCmd::MAV_CMD_NAV_LOITER_TIME, [0.5, 0.5]);
    nan_hold.param1 = f32::NAN;
    let mut body = item_at(&b, 1, MavCmd::MAV_CMD_NAV_WAYPOINT, [0.5, 0.5]);
    body.frame = MavFrame::MAV_FRAME_BODY_FRD;
    let cases = [
        (
            item_at(&b, 1, MavCmd::MAV_CMD_NAV_WAYPOINT, [-0.5, 0.5]),
            MAV_MISSION_INVALID_PARAM6_Y,
        ),
        (
            item_at(&b, 1, MavCmd::MAV_CMD_NAV_LAND, [0.5, 0.5]),
            MAV_MISSION_UNSUPPORTED,
        ),
        (body, MAV_MISSION_UNSUPPORTED_FRAME),
        (nan_hold, MAV_MISSION_INVALID_PARAM1),
    ];
    for (bad, code) in cases {
        let (requested, ack) = upload(&mut b, &[good[0].clone(), bad, good[2].clone()]);
        assert_eq!((requested, ack.mavtype), (vec![0, 1], code));
        assert_eq!(stored(&mut b), before, "after {code:?}");
    }

    // A count beyond the store: NO_SPACE, nothing requested.
    let out = b.gcs(count(65535));
    assert_eq!(ack_of(&out), Some(MAV_MISSION_NO_SPACE));
    assert!(
        texts(&out).iter().any(|t| t.starts_with("Only 700 items")),
        "{out:?}"
    );
    assert_eq!(stored(&mut b), before);

    // An item when no upload is under way: ERROR.
    let out = b.gcs(MavMessage::MISSION_ITEM_INT(good[1].clone()));
    assert_eq!(ack_of(&out), Some(MAV_MISSION_ERROR));
    // A request beyond the end: the count again, and INVALID_SEQUENCE.
    let out = b.gcs(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq: 9,
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    }));
    assert!(matches!(&out[0], MavMessage::MISSION_COUNT(c) if c.count == 3));
    assert_eq!(ack_of(&out), Some(MAV_MISSION_INVALID_SEQUENCE));
    // Fence and rally: the vehicle has none.
    let out = b.gcs(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: 1,
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE,
        opaque_id: 0,
    }));
    assert_eq!(ack_of(&out), Some(MAV_MISSION_UNSUPPORTED));
    assert_eq!(stored(&mut b), before);
}

#[test]
fn an_upload_abandoned_half_way_is_re_requested_then_cancelled_and_changes_nothing() {
    let mut b = bench();
    let good = readme_mission(&b);
    upload(&mut b, &good);
    let before = stored(&mut b);
    b.gcs(count(3));
    b.gcs(MavMessage::MISSION_ITEM_INT(good[0].clone()));
    b.gcs(MavMessage::MISSION_ITEM_INT(good[1].clone()));
    // While it is under way, downloads and other uploaders are refused.
    let other = (254, 1);
    let out = common::bench::on_link(&b.send_from(0, other, count(2)), 0);
    assert_eq!(ack_of(&out), Some(MAV_MISSION_DENIED));
    let list = MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    });
    assert_eq!(ack_of(&b.gcs(list)), Some(MAV_MISSION_DENIED));
    // Silence (wall time): the request is sent again after a second ...
    b.wall_s += 1.5;
    let again = common::bench::on_link(&b.ap.on_timer(b.wall_s), 0);
    assert!(
        matches!(&again[..], [MavMessage::MISSION_REQUEST(r)] if r.seq == 2),
        "{again:?}"
    );
    // ... and after 8 s without an item the upload is given up.
    b.wall_s += 8.0;
    let out = common::bench::on_link(&b.ap.on_timer(b.wall_s), 0);
    assert_eq!(ack_of(&out), Some(MAV_MISSION_OPERATION_CANCELLED));
    assert!(
        texts(&out).contains(&"Mission upload timeout".to_string()),
        "{out:?}"
    );
    assert_eq!(stored(&mut b), before);
    // The abandoned uploader's late item: no upload under way.
    assert_eq!(
        ack_of(&b.gcs(MavMessage::MISSION_ITEM_INT(good[2].clone()))),
        Some(MAV_MISSION_ERROR)
    );
}

#[test]
fn a_lost_request_or_a_lost_final_ack_is_made_good() {
    let mut b = bench();
    let items = readme_mission(&b);
    b.gcs(count(3));
    b.gcs(MavMessage::MISSION_ITEM_INT(items[0].clone()));
    // The client did not hear the request for item 1 and sends item 0 again: asked again.
    let out = b.gcs(MavMessage::MISSION_ITEM_INT(items[0].clone()));
    assert!(
        matches!(&out[..], [MavMessage::MISSION_REQUEST(r)] if r.seq == 1),
        "{out:?}"
    );
    b.gcs(MavMessage::MISSION_ITEM_INT(items[1].clone()));
    let id = b
        .gcs(MavMessage::MISSION_ITEM_INT(items[2].clone()))
        .iter()
        .find_map(|m| match m {
            MavMessage::MISSION_ACK(a) if a.mavtype == MAV_MISSION_ACCEPTED => Some(a.opaque_id),
            _ => None,
        })
        .expect("accepted");
    // It did not hear the final ACK and sends the last item again: acknowledged again.
    let out = b.gcs(MavMessage::MISSION_ITEM_INT(items[2].clone()));
    assert!(
        matches!(&out[..], [MavMessage::MISSION_ACK(a)] if a.mavtype == MAV_MISSION_ACCEPTED && a.opaque_id == id)
    );
    // Another sender's copy of it is no such thing.
    let other = common::bench::on_link(
        &b.send_from(0, (254, 1), MavMessage::MISSION_ITEM_INT(items[2].clone())),
        0,
    );
    assert_eq!(ack_of(&other), Some(MAV_MISSION_ERROR));
}

#[test]
fn the_plan_id_follows_the_plan_and_clearing_empties_it() {
    let mut b = bench();
    assert_eq!(download(&mut b).1, 0, "no plan");
    let mut items = readme_mission(&b);
    let a = upload(&mut b, &items).1.opaque_id;
    items[1] = item_at(&b, 1, MavCmd::MAV_CMD_NAV_WAYPOINT, [1.0, 0.5]);
    let c = upload(&mut b, &items).1.opaque_id;
    assert!(a != 0 && c != 0 && a != c);
    items[1] = item_at(&b, 1, MavCmd::MAV_CMD_NAV_WAYPOINT, [0.5, 0.5]);
    assert_eq!(
        upload(&mut b, &items).1.opaque_id,
        a,
        "the same plan, the same id"
    );
    let out = b.gcs(MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    }));
    assert_eq!(ack_of(&out), Some(MAV_MISSION_ACCEPTED));
    let (got, id) = download(&mut b);
    assert_eq!((got.len(), id), (1, 0), "home only");
    // MAVSDK clears by uploading its placeholder alone.
    upload(&mut b, &items);
    let (_, ack) = upload(&mut b, &[home_placeholder(0.0, 0.0, 0.0)]);
    assert_eq!(
        (ack.mavtype, download(&mut b).0.len()),
        (MAV_MISSION_ACCEPTED, 1)
    );
}

#[test]
fn set_current_is_echoed_and_a_partial_write_replaces_one_item() {
    let mut b = bench();
    let mut items = readme_mission(&b);
    items.push(item_at(&b, 3, MavCmd::MAV_CMD_NAV_WAYPOINT, [1.0, 0.5]));
    upload(&mut b, &items);
    let set = |seq| {
        MavMessage::MISSION_SET_CURRENT(MISSION_SET_CURRENT_DATA {
            target_system: 1,
            target_component: 1,
            seq,
        })
    };
    let out = b.gcs(set(2));
    assert_eq!(
        mission_current(&out).map(|c| (c.seq, c.total)),
        Some((2, 3))
    );
    assert!(b.gcs(set(9)).is_empty(), "no such item: no echo");
    assert_eq!(b.ap.v.auto.current, 2);
    // Item 2 replaced alone.
    let out = b.gcs(MavMessage::MISSION_WRITE_PARTIAL_LIST(
        MISSION_WRITE_PARTIAL_LIST_DATA {
            start_index: 2,
            end_index: 2,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        },
    ));
    assert!(
        matches!(&out[0], MavMessage::MISSION_REQUEST(r) if r.seq == 2),
        "{out:?}"
    );
    let new = item_at(&b, 2, MavCmd::MAV_CMD_NAV_LOITER_UNLIM, [1.5, 0.5]);
    let out = b.gcs(MavMessage::MISSION_ITEM_INT(new.clone()));
    assert_eq!(ack_of(&out), Some(MAV_MISSION_ACCEPTED));
    let (got, _) = download(&mut b);
    assert_eq!(
        wire(&got[1..]),
        wire(&[items[1].clone(), new, items[3].clone()])
    );
    // A range beyond the end: ERROR.
    let out = b.gcs(MavMessage::MISSION_WRITE_PARTIAL_LIST(
        MISSION_WRITE_PARTIAL_LIST_DATA {
            start_index: 3,
            end_index: 7,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        },
    ));
    assert_eq!(ack_of(&out), Some(MAV_MISSION_ERROR));
}

#[test]
fn the_mission_persists_across_a_restart_and_a_damaged_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let store = MissionStore::open(&dir.path().join("sys1"));
    let mut b = bench();
    let items = readme_mission(&b);
    upload(&mut b, &items);
    let saved = b.ap.take_plan_change().expect("the change to persist");
    assert!(b.ap.take_plan_change().is_none(), "once");
    store.save(&saved).unwrap();
    let before = stored(&mut b);
    // A new boot reads it back.
    let cfg = Config::default();
    let domain = cfg.flow.model().unwrap().domain();
    let geo = flowguide_mission::Geo {
        frames: &cfg.frames,
        domain,
    };
    let loaded = MissionStore::open(&dir.path().join("sys1"))
        .load(&geo)
        .unwrap();
    let mut rebooted = Bench::with_items(cfg.clone(), loaded);
    assert_eq!(stored(&mut rebooted), before);
    // Damaged: an error naming the file.
    std::fs::write(store.path(), b"{ not json").unwrap();
    let err = store.load(&geo).unwrap_err().to_string();
    assert!(err.contains("mission.json"), "{err}");
    // An item the frames in force no longer accept.
    let far = WireItem {
        x: 0,
        ..saved[0].clone()
    };
    store.save(&[far]).unwrap();
    let err = store.load(&geo).unwrap_err().to_string();
    assert!(
        err.contains("item 1") && err.contains("INVALID_PARAM"),
        "{err}"
    );
}

#[test]
fn a_guided_goto_is_taken_in_guided_and_refused_elsewhere() {
    let mut b = bench();
    let mut goto = item_at(&b, 0, MavCmd::MAV_CMD_NAV_WAYPOINT, [1.2, 0.6]);
    goto.current = 2;
    goto.autocontinue = 0;
    assert_eq!(
        ack_of(&b.gcs(MavMessage::MISSION_ITEM_INT(goto.clone()))),
        Some(MAV_MISSION_ERROR)
    );
    assert_eq!(b.mode(15), MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(
        ack_of(&b.gcs(MavMessage::MISSION_ITEM_INT(goto.clone()))),
        Some(MAV_MISSION_ACCEPTED)
    );
    let d = b.ap.v.destination().expect("a GUIDED target");
    let want = b.cfg.frames.model_to_ned([1.2, 0.6]);
    // 1e-7 degree is about 1 cm.
    assert!((d.north - want.north).abs() < 0.05 && (d.east - want.east).abs() < 0.05);
    // Outside the domain: the item's own code. current = 3 (an altitude): accepted, ignored.
    let mut out = item_at(&b, 0, MavCmd::MAV_CMD_NAV_WAYPOINT, [3.0, 0.5]);
    out.current = 2;
    assert_eq!(
        ack_of(&b.gcs(MavMessage::MISSION_ITEM_INT(out))),
        Some(MAV_MISSION_INVALID_PARAM6_Y)
    );
    goto.current = 3;
    assert_eq!(
        ack_of(&b.gcs(MavMessage::MISSION_ITEM_INT(goto))),
        Some(MAV_MISSION_ACCEPTED)
    );
    assert_eq!(b.ap.v.destination(), Some(d));
    // No mission was touched.
    assert_eq!(download(&mut b).0.len(), 1);
}

#[test]
fn clear_all_while_auto_flies_the_mission_is_an_error() {
    let mut b = bench();
    let items = readme_mission(&b);
    upload(&mut b, &items);
    assert_eq!(b.mode(10), MavResult::MAV_RESULT_ACCEPTED);
    let out = b.gcs(MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    }));
    assert_eq!(ack_of(&out), Some(MAV_MISSION_ERROR));
    assert_eq!(download(&mut b).0.len(), 3);
}
