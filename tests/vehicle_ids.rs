//! A guidance for vehicle system id 2 answers only requests addressed to (2, 191), so several
//! guidances can share a network.

mod common;

use common::frame;
use flowguide_config::Config;
use flowguide_core::mpc::NoClock;
use flowguide_guidance::{Guidance, Inline};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::MavMessage;

fn read_to(sys: u8) -> MavMessage {
    MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: sys,
        target_component: 191,
        param_id: "MPC_HORIZON".into(),
    })
}

#[test]
fn a_guidance_answers_only_its_own_system_id() {
    let cfg = Config::default();
    let mut g = Inline::new(
        Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()).for_vehicle(2),
        None,
        NoClock,
    );
    assert_eq!(g.vehicle_sys(), 2);
    let to_one = g.on_frame(&frame(255, 190, read_to(1)), 0.0);
    assert!(to_one.is_empty(), "{to_one:?}");
    let to_two = g.on_frame(&frame(255, 190, read_to(2)), 0.0);
    assert!(
        to_two
            .iter()
            .any(|m| matches!(m, MavMessage::PARAM_VALUE(_))),
        "{to_two:?}"
    );
}
