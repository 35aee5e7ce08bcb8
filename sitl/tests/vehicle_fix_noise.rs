//! The vehicle's position fixes carry the configured noise: over a seeded sample the error of
//! LOCAL_POSITION_NED against the true position has mean 0 and standard deviation `noise_m`
//! on each horizontal axis, one draw per fix shared by GLOBAL_POSITION_INT and GPS_RAW_INT;
//! with the defaults every report is the exact state.

mod common;

use common::bench::{still_water, Bench};
use flowguide_config::Config;
use flowguide_core::frames::Ned;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::MavMessage;

/// The noise's standard deviation per axis (m).
const SIGMA_M: f64 = 2.0;
/// Vehicle seconds sampled: 5 Hz reports, 2000 fixes.
const SAMPLE_S: f64 = 400.0;
/// Standard errors allowed: the sample mean's is `sigma / sqrt(n)`, the sample standard
/// deviation's about `sigma / sqrt(2 n)`; 5 of them is a bound a correct generator fails
/// with probability below 1e-6 (and the seed is fixed).
const STANDARD_ERRORS: f64 = 5.0;
/// GLOBAL_POSITION_INT's resolution (1e-7 degree of latitude, m), with margin.
const LATLON_RES_M: f64 = 0.02;

fn bench(noise_m: f64) -> Bench {
    let mut cfg = still_water(Config::default());
    cfg.vehicle.sensing.noise_m = noise_m;
    cfg.vehicle.sensing.seed = 11;
    cfg.validate().unwrap();
    Bench::new(cfg)
}

/// Per step with a LOCAL_POSITION_NED on the companion link (1): (the report's error NED m,
/// GLOBAL_POSITION_INT's error NED m, GPS_RAW_INT's error if one went out too).
fn errors(b: &mut Bench, seconds: f64) -> Vec<(Ned, Ned, Option<Ned>)> {
    let h = b.ap.step_us() as f64 * 1e-6;
    let frames = b.cfg.frames.clone();
    let mut out = Vec::new();
    let end = b.tau_s() + seconds;
    while b.tau_s() < end {
        let sent = b.run_for(h);
        let truth = b.ned();
        let msgs = common::bench::on_link(&sent, 1);
        let diff = |n: Ned| Ned {
            north: n.north - truth.north,
            east: n.east - truth.east,
        };
        let global =
            |lat: i32, lon: i32| diff(frames.global_to_ned(lat as f64 * 1e-7, lon as f64 * 1e-7));
        let mut local = None;
        let mut gpi = None;
        let mut raw = None;
        for m in &msgs {
            match m {
                MavMessage::LOCAL_POSITION_NED(p) => {
                    local = Some(diff(Ned {
                        north: p.x as f64,
                        east: p.y as f64,
                    }))
                }
                MavMessage::GLOBAL_POSITION_INT(p) => gpi = Some(global(p.lat, p.lon)),
                MavMessage::GPS_RAW_INT(p) => {
                    assert_eq!(p.fix_type, GpsFixType::GPS_FIX_TYPE_3D_FIX);
                    raw = Some(global(p.lat, p.lon));
                }
                _ => {}
            }
        }
        if let Some(l) = local {
            out.push((l, gpi.expect("GLOBAL_POSITION_INT with it"), raw));
        }
    }
    out
}

fn close(a: Ned, b: Ned) -> bool {
    (a.north - b.north).abs() < LATLON_RES_M && (a.east - b.east).abs() < LATLON_RES_M
}

#[test]
fn fixes_have_the_configured_noise_one_draw_in_all_three_messages() {
    let mut b = bench(SIGMA_M);
    let e = errors(&mut b, SAMPLE_S);
    let n = e.len() as f64;
    assert!(n >= 1999.0, "{n} reports");
    for axis in [0, 1] {
        let x: Vec<f64> = e
            .iter()
            .map(|(l, _, _)| if axis == 0 { l.north } else { l.east })
            .collect();
        let mean = x.iter().sum::<f64>() / n;
        let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        assert!(
            mean.abs() < STANDARD_ERRORS * SIGMA_M / n.sqrt(),
            "axis {axis}: mean {mean}"
        );
        assert!(
            (sd - SIGMA_M).abs() < STANDARD_ERRORS * SIGMA_M / (2.0 * n).sqrt(),
            "axis {axis}: sd {sd}"
        );
    }
    // One draw per fix: the three messages of a step agree, consecutive fixes do not.
    let mut raws = 0;
    for (l, g, r) in &e {
        assert!(close(*l, *g), "{l:?} {g:?}");
        if let Some(r) = r {
            assert!(close(*l, *r), "{l:?} {r:?}");
            raws += 1;
        }
    }
    assert!(raws >= 399, "GPS_RAW_INT at 1 Hz: {raws}");
    assert!(e.windows(2).all(|w| w[0].0.north != w[1].0.north));
    // Seeded: the same run again gives the same fixes.
    let again = errors(&mut bench(SIGMA_M), 10.0);
    assert_eq!(again.len(), 51, "at boot, then every 0.2 s");
    for (a, b) in again.iter().zip(&e) {
        assert_eq!((a.0.north, a.0.east), (b.0.north, b.0.east));
    }
}

#[test]
fn the_defaults_report_the_exact_state() {
    let mut b = bench(0.0);
    let e = errors(&mut b, 20.0);
    assert_eq!(e.len(), 101, "at boot, then every 0.2 s");
    for (l, g, _) in e {
        // LOCAL_POSITION_NED is f32: exact to its rounding.
        assert!(l.north.abs() < 1e-4 && l.east.abs() < 1e-4, "{l:?}");
        assert!(
            close(
                g,
                Ned {
                    north: 0.0,
                    east: 0.0
                }
            ),
            "{g:?}"
        );
    }
}
