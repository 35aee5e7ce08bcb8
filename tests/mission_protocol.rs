//! The guidance's side of the mission protocol: requests, resends on silence, giving up,
//! downloads and answers for requests out of range.

mod common;

use common::{from_gcs, loiter_item, mission_count};
use flowguide_config::Config;
use flowguide_core::mpc::NoClock;
use flowguide_guidance::upload::{MISSION_RESEND_S, MISSION_RETRIES};
use flowguide_guidance::{Guidance, Inline};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::MavMessage;

fn requests(out: &[MavMessage]) -> Vec<u16> {
    out.iter()
        .filter_map(|m| match m {
            MavMessage::MISSION_REQUEST_INT(r) => Some(r.seq),
            _ => None,
        })
        .collect()
}

#[test]
fn silence_is_met_with_resends_then_a_cancel() {
    let cfg = Config::default();
    let mut g = Inline::new(
        Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()),
        None,
        NoClock,
    );
    let out = g.on_frame(&from_gcs(mission_count(2)), 0.0);
    assert_eq!(requests(&out), vec![0]);
    // Nothing before the resend interval.
    assert!(g.on_timer(MISSION_RESEND_S * 0.5).is_empty());
    let mut t = 0.0;
    for _ in 0..MISSION_RETRIES {
        t += MISSION_RESEND_S * 1.01;
        assert_eq!(requests(&g.on_timer(t)), vec![0]);
    }
    t += MISSION_RESEND_S * 1.01;
    let out = g.on_timer(t);
    assert!(out.iter().any(|m| matches!(m, MavMessage::MISSION_ACK(a)
        if a.mavtype == MavMissionResult::MAV_MISSION_OPERATION_CANCELLED
            && a.target_system == 255 && a.target_component == 190)));
    assert!(g.on_timer(t + 10.0).is_empty(), "given up for good");
}

#[test]
fn download_and_out_of_range_requests() {
    let cfg = Config::default();
    let mut g = Inline::new(
        Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()),
        None,
        NoClock,
    );
    g.on_frame(&from_gcs(mission_count(1)), 0.0);
    let out = g.on_frame(&from_gcs(loiter_item(0, 500_000, 500_000)), 0.1);
    assert!(out.iter().any(|m| matches!(m, MavMessage::MISSION_ACK(a)
        if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED)));
    let list = MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 191,
        ..Default::default()
    });
    let out = g.on_frame(&from_gcs(list), 0.2);
    assert!(matches!(&out[..], [MavMessage::MISSION_COUNT(c)] if c.count == 1));
    let req = |seq| {
        from_gcs(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system: 1,
            target_component: 191,
            ..Default::default()
        }))
    };
    let out = g.on_frame(&req(0), 0.3);
    assert!(matches!(&out[..], [MavMessage::MISSION_ITEM_INT(i)]
        if i.x == 500_000 && i.command == MavCmd::MAV_CMD_NAV_LOITER_UNLIM));
    let out = g.on_frame(&req(5), 0.4);
    assert!(matches!(&out[..], [MavMessage::MISSION_ACK(a)]
        if a.mavtype == MavMissionResult::MAV_MISSION_INVALID_SEQUENCE));
}
