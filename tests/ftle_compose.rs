//! A composed FTLE series agrees with directly integrated fields away from the ridges.

use flowguide::compose::{series, validate, SeriesSpec};
use flowguide::flow::{DoubleGyre, FlowField};
use flowguide::ftle::{ftle, Grid, DEFAULT_STEP};

/// Median and 95th-percentile |composed - direct| allowed (measured at 201 x 101, T = 5:
/// 3.0e-6 and 4.0e-4; the top percent of the points, on the ridges, differ by up to 0.37).
const MEDIAN_TOL: f64 = 1e-5;
const P95_TOL: f64 = 1.5e-3;

#[test]
fn composed_series_matches_direct_fields_off_the_ridges() {
    let flow = DoubleGyre::default();
    let grid = Grid::over(flow.domain(), 201, 101);
    let (h, t) = (0.1, 5.0);
    assert_eq!(validate(&flow, &grid, t, h).unwrap(), 50);
    for duration in [t, -t] {
        let spec = SeriesSpec {
            t0: 0.0,
            frames: 3,
            frame_step: h,
            duration,
            step: DEFAULT_STEP,
        };
        let s = series(&flow, &grid, &spec, &mut |_, _| {});
        for (k, f) in s.iter().enumerate() {
            let direct = ftle(&flow, &grid, k as f64 * h, duration, DEFAULT_STEP);
            let mut e: Vec<f64> = f
                .sigma
                .iter()
                .zip(&direct.sigma)
                .map(|(a, b)| (a - b).abs())
                .collect();
            e.sort_by(f64::total_cmp);
            let (median, p95) = (e[e.len() / 2], e[e.len() * 95 / 100]);
            assert!(
                median < MEDIAN_TOL && p95 < P95_TOL,
                "T {duration} frame {k}: {median} {p95}"
            );
        }
    }
}
