//! Parameters and the mission persist in the state directory and come back after a restart;
//! writes leave no partial files behind, and a write that fails is told to the ground station.

mod common;

use common::{from_gcs, param_set};
use flowguide_config::Config;
use flowguide_core::mpc::NoClock;
use flowguide_guidance::store::Store;
use flowguide_guidance::Inline;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::MavMessage;

fn upload(g: &mut Inline<flowguide_core::flow::Flow>, items: &[(i32, i32)]) -> Vec<MavMessage> {
    let mut out = g.on_frame(
        &from_gcs(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: items.len() as u16,
            target_system: 1,
            target_component: 191,
            ..Default::default()
        })),
        0.0,
    );
    for (seq, &(x, y)) in items.iter().enumerate() {
        out.extend(g.on_frame(
            &from_gcs(MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
                seq: seq as u16,
                command: MavCmd::MAV_CMD_NAV_WAYPOINT,
                frame: MavFrame::MAV_FRAME_LOCAL_NED,
                x,
                y,
                target_system: 1,
                target_component: 191,
                ..Default::default()
            })),
            0.0,
        ));
    }
    out
}

#[test]
fn params_and_mission_survive_a_restart() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = Config::default();
    {
        let store = Store::open(dir.path()).unwrap();
        let g = store
            .restore(cfg.flow.model().unwrap().clone(), &cfg.guidance_config())
            .unwrap();
        let mut g = Inline::new(g, Some(store), NoClock);
        g.on_frame(&from_gcs(param_set("MPC_HORIZON", 6.0)), 0.0);
        g.on_frame(&from_gcs(param_set("MPC_R_OVER_Q", 5.0)), 0.0);
        let out = upload(&mut g, &[(500_000, 500_000), (500_000, 1_500_000)]);
        assert!(out.iter().any(|m| matches!(m, MavMessage::MISSION_ACK(a)
            if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED)));
        // A refused value is not persisted.
        g.on_frame(&from_gcs(param_set("MPC_DT", -1.0)), 0.0);
    }
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(names.iter().all(|n| !n.contains(".tmp")), "{names:?}");
    let g = Store::open(dir.path())
        .unwrap()
        .restore(cfg.flow.model().unwrap().clone(), &cfg.guidance_config())
        .unwrap();
    assert_eq!(g.config().mpc.horizon, 6.0);
    assert_eq!(g.config().mpc.r_over_q, 5.0);
    assert_eq!(g.config().mpc.dt, cfg.mpc.dt);
    let targets: Vec<_> = g.mission().items().iter().map(|i| i.target).collect();
    assert_eq!(targets, vec![Some([0.5, 0.5]), Some([1.5, 0.5])]);
}

#[test]
fn a_damaged_state_file_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("params.json"), "{ half").unwrap();
    let cfg = Config::default();
    let e = Store::open(dir.path())
        .unwrap()
        .restore(cfg.flow.model().unwrap().clone(), &cfg.guidance_config())
        .err()
        .expect("damaged file refused");
    assert!(e.to_string().contains("params.json"), "{e}");
}

#[test]
fn a_failed_save_is_told_to_the_ground_station_and_the_change_stays_in_force() {
    let dir = tempfile::tempdir().unwrap();
    let state = dir.path().join("state");
    let cfg = Config::default();
    let store = Store::open(&state).unwrap();
    let mut g = Inline::new(
        store
            .restore(cfg.flow.model().unwrap().clone(), &cfg.guidance_config())
            .unwrap(),
        Some(store),
        NoClock,
    );
    // The state directory turns into a file: every write into it fails.
    std::fs::remove_dir(&state).unwrap();
    std::fs::write(&state, "not a directory").unwrap();
    let out = g.on_frame(&from_gcs(param_set("MPC_HORIZON", 6.0)), 0.0);
    let kinds: Vec<_> = out
        .iter()
        .map(|m| match m {
            MavMessage::STATUSTEXT(s) => flowguide_mavlink::out::text_of(&s.text[..]),
            MavMessage::PARAM_VALUE(p) => format!("PARAM_VALUE {}", p.param_value),
            other => format!("{other:?}"),
        })
        .collect();
    assert_eq!(kinds, vec!["cannot save params", "PARAM_VALUE 6"]);
    assert_eq!(g.config().mpc.horizon, 6.0);
    let out = upload(&mut g, &[(500_000, 500_000)]);
    assert!(out.iter().any(|m| matches!(m, MavMessage::STATUSTEXT(s)
        if flowguide_mavlink::out::text_of(&s.text[..]) == "cannot save mission")));
    assert_eq!(g.mission().items().len(), 1);
}

#[test]
fn a_mission_file_is_checked_again_and_one_of_an_earlier_release_still_loads() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = Config::default();
    let restore = || {
        Store::open(dir.path())
            .unwrap()
            .restore(cfg.flow.model().unwrap().clone(), &cfg.guidance_config())
    };
    // As earlier releases wrote it: each item with its model-frame target and radius too.
    let item = |x: i32| {
        format!(
            r#"{{"command":16,"frame":1,"params":[0.0,0.0,0.0,0.0],"x":{x},"y":500000,"z":0.0,
            "autocontinue":1,"target":[0.5,0.5],"nav":{{"kind":"waypoint","radius_m":5.0}}}}"#
        )
    };
    let file = |x: i32| {
        format!(
            r#"{{"items":[{}],"current":0,"active":true,"arrived_at":null,"reported":false,"finished":false}}"#,
            item(x)
        )
    };
    std::fs::write(dir.path().join("mission.json"), file(500_000)).unwrap();
    let g = restore().unwrap();
    assert_eq!(g.mission().items()[0].target, Some([0.5, 0.5]));
    assert!(g.mission().active);
    // 150 m north of a domain 100 m tall: refused now, an error naming the file.
    std::fs::write(dir.path().join("mission.json"), file(1_500_000)).unwrap();
    let e = restore().err().expect("an item off the domain refused");
    assert!(
        e.to_string().contains("mission.json") && e.to_string().contains("INVALID_PARAM5_X"),
        "{e}"
    );
}
