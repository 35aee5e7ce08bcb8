//! The guidance's side of the mission protocol (`flowguide-mission`'s server, as ArduPilot
//! speaks it): requests, resends on silence, giving up, downloads and answers for requests out
//! of range.

mod common;

use common::{from_gcs, loiter_item, mission_count};
use flowguide_config::Config;
use flowguide_core::flow::Flow;
use flowguide_core::mpc::NoClock;
use flowguide_guidance::mission::options;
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

/// The guidance on the default config, no vehicle heard yet.
fn guidance() -> Inline<Flow> {
    let cfg = Config::default();
    Inline::new(
        Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()),
        None,
        NoClock,
    )
}

#[test]
fn silence_is_met_with_resends_then_a_cancel() {
    let mut g = guidance();
    let (resend_s, abandon_s) = (options().resend_s, options().abandon_s);
    let out = g.on_frame(&from_gcs(mission_count(2)), 0.0);
    assert_eq!(requests(&out), vec![0]);
    // Nothing before the resend interval.
    assert!(g.on_timer(resend_s * 0.5).is_empty());
    // The request again every resend interval until the upload is given up.
    let step = resend_s * 1.01;
    let mut t = step;
    while t <= abandon_s {
        assert_eq!(requests(&g.on_timer(t)), vec![0], "at {t} s");
        t += step;
    }
    let out = g.on_timer(t);
    assert!(out.iter().any(|m| matches!(m, MavMessage::MISSION_ACK(a)
        if a.mavtype == MavMissionResult::MAV_MISSION_OPERATION_CANCELLED
            && a.target_system == 255 && a.target_component == 190)));
    assert!(g.on_timer(t + 10.0).is_empty(), "given up for good");
}

#[test]
fn download_and_out_of_range_requests() {
    let mut g = guidance();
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
    // Beyond the end: the count again (as ArduPilot educates the ground station), and
    // INVALID_SEQUENCE.
    let out = g.on_frame(&req(5), 0.4);
    assert!(
        matches!(&out[..], [MavMessage::MISSION_COUNT(c), MavMessage::MISSION_ACK(a)]
        if c.count == 1 && a.mavtype == MavMissionResult::MAV_MISSION_INVALID_SEQUENCE)
    );
}

#[test]
fn an_item_the_guidance_does_not_fly_ends_the_upload_and_keeps_the_mission() {
    let mut g = guidance();
    g.on_frame(&from_gcs(mission_count(1)), 0.0);
    g.on_frame(&from_gcs(loiter_item(0, 500_000, 500_000)), 0.1);
    // A return to launch: a valid item, which the vehicle flies but the guidance does not.
    g.on_frame(&from_gcs(mission_count(1)), 0.2);
    let rtl = MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        command: MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
        target_system: 1,
        target_component: 191,
        ..Default::default()
    });
    let out = g.on_frame(&from_gcs(rtl), 0.3);
    assert!(out.iter().any(|m| matches!(m, MavMessage::MISSION_ACK(a)
        if a.mavtype == MavMissionResult::MAV_MISSION_UNSUPPORTED)));
    assert_eq!(g.mission().items().len(), 1);
    assert_eq!(
        g.mission().items()[0].wire.command,
        MavCmd::MAV_CMD_NAV_LOITER_UNLIM as u16
    );
    // Given up: no request follows.
    assert!(g.on_timer(5.0).is_empty());
}
