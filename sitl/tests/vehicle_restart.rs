//! Over UDP, as a ground station sees it: a mission uploaded to the vehicle (component 1) is
//! stored in its state directory and comes back after the vehicle restarts, with the same plan
//! id; a mission addressed to the guidance (component 191) is still routed to the companion
//! link and left alone by the vehicle. Every exchange is re-requested until answered.

#![allow(deprecated)] // MISSION_REQUEST: what ArduPilot sends

mod common;

use common::{quiet_config, Client, Vehicle, WAIT};
use flowguide_mavlink::codec::Frame;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::MavMessage;
use flowguide_vehicle::RunOptions;

const TRIES: usize = 10;

fn count(n: u16, comp: u8) -> MavMessage {
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: n,
        target_system: 1,
        target_component: comp,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    })
}

#[allow(deprecated)]
fn items(cfg: &flowguide_config::Config) -> Vec<MISSION_ITEM_INT_DATA> {
    let at = |seq, cmd, p| {
        let (lat, lon) = cfg.frames.model_to_global(p);
        MISSION_ITEM_INT_DATA {
            seq,
            command: cmd,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            x: (lat * 1e7).round() as i32,
            y: (lon * 1e7).round() as i32,
            target_system: 1,
            target_component: 1,
            autocontinue: 1,
            ..Default::default()
        }
    };
    vec![
        at(0, MavCmd::MAV_CMD_NAV_WAYPOINT, [0.0, 0.0]),
        at(1, MavCmd::MAV_CMD_NAV_WAYPOINT, [0.5, 0.5]),
        at(2, MavCmd::MAV_CMD_NAV_LOITER_UNLIM, [0.5, 0.5]),
    ]
}

fn from_vehicle(f: &Frame) -> bool {
    f.sys() == 1 && f.comp() == 1
}

/// Uploads `items`, answering each MISSION_REQUEST; the final ACK's plan id.
fn upload(gcs: &mut Client, items: &[MISSION_ITEM_INT_DATA]) -> u32 {
    gcs.reply(&count(items.len() as u16, 1));
    for _ in 0..TRIES * items.len() {
        let got = gcs.wait(WAIT, |f| {
            from_vehicle(f)
                && matches!(
                    f.msg,
                    MavMessage::MISSION_REQUEST(_) | MavMessage::MISSION_ACK(_)
                )
        });
        match got.map(|f| f.msg) {
            Some(MavMessage::MISSION_REQUEST(r)) => {
                gcs.reply(&MavMessage::MISSION_ITEM_INT(items[r.seq as usize].clone()))
            }
            Some(MavMessage::MISSION_ACK(a)) => {
                assert_eq!(a.mavtype, MavMissionResult::MAV_MISSION_ACCEPTED);
                return a.opaque_id;
            }
            _ => gcs.reply(&count(items.len() as u16, 1)),
        }
    }
    panic!("the upload did not finish");
}

/// The vehicle's mission (x, y of each item) and plan id.
fn download(gcs: &mut Client) -> (Vec<(i32, i32)>, u32) {
    let list = MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    });
    let (n, id) = (0..TRIES)
        .find_map(|_| {
            gcs.reply(&list);
            match gcs.wait(WAIT, |f| {
                from_vehicle(f) && matches!(f.msg, MavMessage::MISSION_COUNT(_))
            }) {
                Some(Frame {
                    msg: MavMessage::MISSION_COUNT(c),
                    ..
                }) => Some((c.count, c.opaque_id)),
                _ => None,
            }
        })
        .expect("MISSION_COUNT");
    let items = (0..n)
        .map(|seq| {
            (0..TRIES)
                .find_map(|_| {
                    gcs.reply(&MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                        seq,
                        target_system: 1,
                        target_component: 1,
                        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                    }));
                    match gcs.wait(WAIT, |f| {
                        from_vehicle(f)
                            && matches!(&f.msg, MavMessage::MISSION_ITEM_INT(i) if i.seq == seq)
                    }) {
                        Some(Frame {
                            msg: MavMessage::MISSION_ITEM_INT(i),
                            ..
                        }) => Some((i.x, i.y)),
                        _ => None,
                    }
                })
                .expect("the item")
        })
        .collect();
    (items, id)
}

fn start(cfg: &flowguide_config::Config, gcs: &Client, dir: &std::path::Path) -> Vehicle {
    let options = RunOptions {
        state_dir: Some(dir.to_path_buf()),
        ..Default::default()
    };
    Vehicle::start_with(cfg.clone(), &[gcs.port()], None, options)
}

#[test]
fn the_mission_survives_a_restart_and_the_guidances_is_routed_to_it() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = quiet_config();
    let mut gcs = Client::listen(255, 190);
    let mut companion = Client::listen(1, 191);
    let v = start(&cfg, &gcs, dir.path());
    gcs.wait(WAIT, from_vehicle).expect("vehicle heard");
    let up = items(&cfg);
    let id = upload(&mut gcs, &up);
    assert_ne!(id, 0);
    let (before, id_before) = download(&mut gcs);
    assert_eq!(id_before, id);
    assert_eq!(&before[1..], &[(up[1].x, up[1].y), (up[2].x, up[2].y)]);

    // A mission for the guidance goes to the companion link, and the vehicle leaves it alone.
    // The companion's heartbeat is how the vehicle learns its link: sent with every try.
    let forwarded = (0..TRIES).find_map(|_| {
        companion.send_to(
            v.companion_port,
            &MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                ..Default::default()
            }),
        );
        gcs.reply(&count(2, 191));
        companion.wait(WAIT, |f| {
            f.sys() == 255
                && matches!(&f.msg, MavMessage::MISSION_COUNT(c) if c.target_component == 191)
        })
    });
    assert!(forwarded.is_some(), "routed to the guidance");
    assert!(
        gcs.wait(WAIT / 5, |f| from_vehicle(f)
            && matches!(
                f.msg,
                MavMessage::MISSION_REQUEST(_)
                    | MavMessage::MISSION_REQUEST_INT(_)
                    | MavMessage::MISSION_ACK(_)
            ))
        .is_none(),
        "not answered by the vehicle"
    );
    v.stop();

    // A new boot on the same state directory holds the same plan.
    let mut gcs2 = Client::listen(255, 190);
    let v2 = start(&cfg, &gcs2, dir.path());
    gcs2.wait(WAIT, from_vehicle).expect("vehicle heard again");
    let (after, id_after) = download(&mut gcs2);
    assert_eq!((after, id_after), (before, id));
    v2.stop();
}
