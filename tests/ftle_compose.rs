//! Composed FTLE series against directly integrated fields: the doubling scheme away from the
//! ridges, the slide scheme near its anchors, and the slide scheme's error control.

use flowguide_core::flow::{DoubleGyre, FlowField};
use flowguide_core::lcs::compose::{
    collect, validate, validate_scheme, Scheme, SeriesSpec, SlideSettings,
};
use flowguide_core::lcs::ftle::{ftle, FtleField, Grid, DEFAULT_STEP};

/// Doubling: median and 95th-percentile |composed - direct| allowed (measured at 201 x 101,
/// T = 5: 3.0e-6 and 4.0e-4; the top percent of the points, on the ridges, differ by up to 0.37).
const MEDIAN_TOL: f64 = 1e-5;
const P95_TOL: f64 = 1.5e-3;
/// Slide, one or two slides from the anchor: median and 95th percentile allowed (measured
/// at 201 x 101, T = +-5: median 7.9e-6 - 1.6e-5, 95th percentile 9.1e-4 - 2.0e-3; this
/// grid is coarse, so more of it is "on a ridge" than at 501 x 251).
const SLIDE_MEDIAN_TOL: f64 = 5e-5;
const SLIDE_P95_TOL: f64 = 5e-3;
/// Slide with an error tolerance far below any interpolation error: every node is integrated
/// directly, so the field is the direct one (the batch advection is lane-independent).
const REDO_ALL_TOL: f64 = 1e-300;

fn errors(a: &FtleField, b: &FtleField) -> (f64, f64, f64) {
    let mut e: Vec<f64> = a
        .sigma
        .iter()
        .zip(&b.sigma)
        .map(|(x, y)| (x - y).abs())
        .collect();
    e.sort_by(f64::total_cmp);
    (e[e.len() / 2], e[e.len() * 95 / 100], e[e.len() - 1])
}

fn setup() -> (DoubleGyre, Grid) {
    let flow = DoubleGyre::default();
    let grid = Grid::over(flow.domain(), 201, 101);
    (flow, grid)
}

fn spec(frames: usize, duration: f64) -> SeriesSpec {
    SeriesSpec {
        t0: 0.0,
        frames,
        frame_step: 0.1,
        duration,
        step: DEFAULT_STEP,
    }
}

#[test]
fn doubled_series_matches_direct_fields_off_the_ridges() {
    let (flow, grid) = setup();
    assert_eq!(validate(&flow, &grid, 5.0, 0.1).unwrap(), 50);
    for duration in [5.0, -5.0] {
        let s = collect(&flow, &grid, &spec(3, duration), Scheme::Doubling);
        for (k, f) in s.iter().enumerate() {
            let direct = ftle(&flow, &grid, k as f64 * 0.1, duration, DEFAULT_STEP);
            let (median, p95, _) = errors(f, &direct);
            assert!(
                median < MEDIAN_TOL && p95 < P95_TOL,
                "T {duration} frame {k}: {median} {p95}"
            );
        }
    }
}

#[test]
fn slid_frames_match_direct_fields_and_the_anchor_is_direct() {
    let (flow, grid) = setup();
    let scheme = Scheme::Slide(SlideSettings {
        anchor_every: 5,
        tol: None,
    });
    for duration in [5.0, -5.0] {
        validate_scheme(&flow, &grid, duration, 0.1, scheme).unwrap();
        let s = collect(&flow, &grid, &spec(5, duration), scheme);
        for (k, f) in s.iter().enumerate() {
            let direct = ftle(&flow, &grid, k as f64 * 0.1, duration, DEFAULT_STEP);
            if k == 2 {
                // The anchor of frames 0..5.
                assert_eq!(f.sigma, direct.sigma);
                continue;
            }
            let (median, p95, _) = errors(f, &direct);
            assert!(
                median < SLIDE_MEDIAN_TOL && p95 < SLIDE_P95_TOL,
                "T {duration} frame {k}: {median} {p95}"
            );
        }
    }
}

#[test]
fn error_control_falls_back_to_direct_integration() {
    let (flow, grid) = setup();
    let tight = Scheme::Slide(SlideSettings {
        anchor_every: 4,
        tol: Some(REDO_ALL_TOL),
    });
    let loose = Scheme::Slide(SlideSettings {
        anchor_every: 4,
        tol: Some(1e-3),
    });
    let free = Scheme::Slide(SlideSettings {
        anchor_every: 4,
        tol: None,
    });
    let duration = 5.0;
    let (t, l, f) = (
        collect(&flow, &grid, &spec(4, duration), tight),
        collect(&flow, &grid, &spec(4, duration), loose),
        collect(&flow, &grid, &spec(4, duration), free),
    );
    for k in 0..4 {
        let direct = ftle(&flow, &grid, k as f64 * 0.1, duration, DEFAULT_STEP);
        assert_eq!(t[k].sigma, direct.sigma, "frame {k}");
        // Frame 3 is two slides from the anchor (frame 1): error control must not make it worse.
        let (_, lp95, lmax) = errors(&l[k], &direct);
        let (_, fp95, fmax) = errors(&f[k], &direct);
        assert!(lp95 <= fp95 && lmax <= fmax, "frame {k}");
    }
}

/// The default slide (error control on): largest |composed - direct| allowed at any node.
/// Measured on this test's coarse grid, frames 0..11 at T = +-5: largest 3.63e-2 (frame 4,
/// T = 5; 10 of the 24 frames stay below 2e-3); on the benchmark's 501 x 251 grid the largest
/// is 7.7e-3 (docs/ftle.md). The coarser the grid, the less a slide's error is controlled.
const DEFAULT_MAX_TOL: f64 = 5e-2;

#[test]
fn the_default_slide_is_accurate_at_every_node() {
    let (flow, grid) = setup();
    let scheme = Scheme::Slide(SlideSettings::default());
    for duration in [5.0, -5.0] {
        let s = collect(&flow, &grid, &spec(12, duration), scheme);
        for (k, f) in s.iter().enumerate() {
            let direct = ftle(&flow, &grid, k as f64 * 0.1, duration, DEFAULT_STEP);
            let (_, _, max) = errors(f, &direct);
            assert!(max < DEFAULT_MAX_TOL, "T {duration} frame {k}: max {max}");
        }
    }
}
