//! `flowguide ftle`: the `.npy` holds the field the library computes, in numpy's format;
//! bad input exits with code 2 naming the field and writes nothing.

mod common;

use std::process::Command;

use flowguide_core::flow::{DoubleGyre, FlowField};
use flowguide_core::lcs::ftle::{ftle, Grid};

use common::cli::read_npy;

fn run(args: &[&str], out: &std::path::Path) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_flowguide"))
        .arg("ftle")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("flowguide runs");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

/// Runs `flowguide ftle ARGS --out DIR/NAME`, which must succeed; the file's bytes and its
/// parsed (shape, data).
fn ftle_npy(dir: &std::path::Path, name: &str, args: &[&str]) -> (Vec<u8>, Vec<usize>, Vec<f64>) {
    let out = dir.join(name);
    let (code, err) = run(args, &out);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&out).unwrap();
    let (shape, data) = read_npy(&bytes);
    (bytes, shape, data)
}

#[test]
fn npy_holds_the_library_field_forward_then_backward() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "--t0",
        "0.5",
        "--duration",
        "5",
        "--nx",
        "41",
        "--ny",
        "21",
        "--both",
    ];
    let (bytes, shape, data) = ftle_npy(dir.path(), "f.npy", &args);
    assert_eq!(shape, vec![2, 21, 41]);
    let g = DoubleGyre::default();
    let grid = Grid::over(g.domain(), 41, 21);
    let fwd = ftle(&g, &grid, 0.5, 5.0, 0.1);
    let bwd = ftle(&g, &grid, 0.5, -5.0, 0.1);
    // Row-major with row j = y_j, forward then backward.
    assert_eq!(&data[..41 * 21], &fwd.sigma[..]);
    assert_eq!(&data[41 * 21..], &bwd.sigma[..]);
    let (again, _, _) = ftle_npy(dir.path(), "g.npy", &args);
    assert_eq!(bytes, again, "deterministic");
}

#[test]
fn frames_add_a_leading_axis() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "--t0",
        "0",
        "--duration",
        "-3",
        "--nx",
        "11",
        "--ny",
        "6",
        "--frames",
        "3",
        "--frame-step",
        "0.5",
    ];
    let (_, shape, data) = ftle_npy(dir.path(), "f.npy", &args);
    assert_eq!(shape, vec![3, 6, 11]);
    let g = DoubleGyre::default();
    let grid = Grid::over(g.domain(), 11, 6);
    assert_eq!(&data[2 * 66..], &ftle(&g, &grid, 1.0, -3.0, 0.1).sigma[..]);
}

#[test]
fn composed_frames_land_in_order_with_both_directions() {
    // Slide, anchors every 3: frame 1 of frames 0..3 is integrated directly, so it is the
    // library's direct field exactly; the slid frames are the library's composed ones.
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "--t0",
        "0",
        "--duration",
        "2",
        "--nx",
        "41",
        "--ny",
        "21",
        "--frames",
        "3",
        "--compose",
        "--anchor-every",
        "3",
        "--both",
    ];
    let (bytes, shape, data) = ftle_npy(dir.path(), "f.npy", &args);
    assert_eq!(shape, vec![3, 2, 21, 41]);
    let g = DoubleGyre::default();
    let grid = Grid::over(g.domain(), 41, 21);
    let n = 41 * 21;
    assert_eq!(
        &data[2 * n..3 * n],
        &ftle(&g, &grid, 0.1, 2.0, 0.1).sigma[..]
    );
    assert_eq!(
        &data[3 * n..4 * n],
        &ftle(&g, &grid, 0.1, -2.0, 0.1).sigma[..]
    );
    let spec = |d: f64| flowguide_core::lcs::compose::SeriesSpec {
        t0: 0.0,
        frames: 3,
        frame_step: 0.1,
        duration: d,
        step: 0.1,
    };
    let scheme =
        flowguide_core::lcs::compose::Scheme::Slide(flowguide_core::lcs::compose::SlideSettings {
            anchor_every: 3,
            // The command's default error control is the library's.
            ..Default::default()
        });
    let fwd = flowguide_core::lcs::compose::collect(&g, &grid, &spec(2.0), scheme);
    let bwd = flowguide_core::lcs::compose::collect(&g, &grid, &spec(-2.0), scheme);
    for k in 0..3 {
        assert_eq!(
            &data[2 * k * n..(2 * k + 1) * n],
            &fwd[k].sigma[..],
            "frame {k} fwd"
        );
        assert_eq!(
            &data[(2 * k + 1) * n..(2 * k + 2) * n],
            &bwd[k].sigma[..],
            "frame {k} bwd"
        );
    }
    let (again, _, _) = ftle_npy(dir.path(), "g.npy", &args);
    assert_eq!(bytes, again, "deterministic");
}

#[test]
fn bad_input_is_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f.npy");
    let cases: &[(&[&str], &str)] = &[
        (&["--t0", "0", "--duration", "5", "--nx", "2"], "ftle.nx"),
        (&["--t0", "0", "--duration", "5", "--ny", "1"], "ftle.ny"),
        (&["--t0", "0", "--duration", "0"], "ftle.duration"),
        (&["--t0", "nan", "--duration", "5"], "ftle.t0"),
        (
            &["--t0", "0", "--duration", "5", "--omega", "nan"],
            "flow.omega",
        ),
        (
            &["--t0", "0", "--duration", "5", "--x-range", "0,2.5"],
            "ftle.grid",
        ),
        (
            &["--t0", "0", "--duration", "5", "--step", "0"],
            "ftle.step",
        ),
        (&["--duration", "5"], "--t0"),
        (
            &["--t0", "0", "--duration", "5", "--aux-delta", "-1"],
            "ftle.aux_delta",
        ),
        (
            &[
                "--t0",
                "0",
                "--duration",
                "5",
                "--nx",
                "11",
                "--aux-delta",
                "0.5",
            ],
            "ftle.aux_delta",
        ),
        (
            &[
                "--t0",
                "0",
                "--duration",
                "1.05",
                "--frames",
                "2",
                "--compose",
                "doubling",
            ],
            "ftle.duration",
        ),
        (
            &[
                "--t0",
                "0",
                "--duration",
                "1",
                "--frames",
                "2",
                "--compose",
                "--x-range",
                "0,1",
            ],
            "ftle.x_range",
        ),
        (
            &[
                "--t0",
                "0",
                "--duration",
                "1",
                "--frames",
                "2",
                "--compose",
                "slide",
                "--anchor-every",
                "0",
            ],
            "ftle.anchor_every",
        ),
        (
            &[
                "--t0",
                "0",
                "--duration",
                "1",
                "--frames",
                "2",
                "--compose",
                "--slide-tol",
                "-1",
            ],
            "ftle.slide_tol",
        ),
        (
            &[
                "--t0",
                "0",
                "--duration",
                "1",
                "--frames",
                "2",
                "--compose",
                "doubling",
                "--slide-tol",
                "1e-3",
            ],
            "--slide-tol",
        ),
    ];
    for (args, field) in cases {
        let (code, err) = run(args, &out);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(field), "{args:?} must name {field}: {err}");
        assert!(!out.exists(), "{args:?} wrote a file");
    }
}
