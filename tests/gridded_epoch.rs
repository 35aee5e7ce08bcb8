//! One flow loader with its time origin explicit: a forecast and a truth from two gridded
//! files with different first times share one model time. Without `[frames] epoch` model
//! time 0 is the forecast file's first time, and the truth is read about that same epoch
//! (its own first time lands 6 h later), not about its own first time; loading changes
//! nothing in the config.

use flowguide_config::Config;
use flowguide_core::flow::FlowField;
use flowguide_core::frames::UtcTime;
use flowguide_netcdf::synth::{self, SynthSpec};

/// Hours between the two files' first times.
const LAG_H: f64 = 6.0;
/// Model times are hours here (`time_scale_s = 3600`); a start read off by a second fails.
const TIME_TOL: f64 = 1e-9;

fn write(path: &std::path::Path, start: &str) {
    let spec = SynthSpec {
        nx: 40,
        ny: 30,
        frames: 24,
        hours_per_frame: 1.0,
        depths: vec![0.0],
        start: UtcTime::parse(start).unwrap(),
    };
    synth::write(&spec, path, &mut |_| {}).unwrap();
}

fn config(forecast: &std::path::Path, truth: &std::path::Path, epoch: Option<&str>) -> Config {
    let epoch = epoch
        .map(|e| format!("epoch = \"{e}\"\n"))
        .unwrap_or_default();
    let text = format!(
        "[flow]\nkind = \"gridded\"\nfile = \"{}\"\n\
         [plant_flow]\nkind = \"gridded\"\nfile = \"{}\"\n\
         [frames]\nlen_scale_m = 10000.0\ntime_scale_s = 3600.0\norigin_lat = 24.5\norigin_lon = -89.0\n{epoch}\
         [scenario]\nstart = [20.2, -5.6]\ngoal = [-20.2, 11.1]\nduration = 4.0\n",
        forecast.display(),
        truth.display()
    );
    let cfg = Config::from_toml_str(&text, "two files").unwrap();
    cfg.validate().unwrap();
    cfg
}

/// The model time of the first frame of `flow` (a gridded one).
fn first_time(flow: &flowguide_core::flow::Flow) -> f64 {
    flow.as_gridded().expect("a gridded flow").layout().t.start
}

#[test]
fn the_truth_is_read_about_the_forecasts_epoch() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("forecast.nc"), dir.path().join("truth.nc"));
    write(&a, "2024-01-01T00:00:00Z");
    write(&b, "2024-01-01T06:00:00Z");

    let cfg = config(&a, &b, None);
    let forecast = cfg.load_flow().unwrap();
    assert_eq!(forecast.epoch, Some(UtcTime::parse("2024-01-01").unwrap()));
    assert!(first_time(&forecast.flow).abs() < TIME_TOL);
    let truth = cfg.load_plant_flow(&forecast).unwrap().expect("a truth");
    let t_truth = first_time(truth.base());
    assert!(
        (t_truth - LAG_H).abs() < TIME_TOL,
        "truth starts at {t_truth}"
    );
    assert_eq!(truth.data_span().unwrap().0, t_truth);
    // Loading wrote nothing into the config.
    assert_eq!(cfg.frames.epoch, None);
    assert_eq!(cfg.frames_of(&forecast).epoch, forecast.epoch);

    // With `[frames] epoch` both files are read about it.
    let cfg = config(&a, &b, Some("2024-01-01T03:00:00Z"));
    let forecast = cfg.load_flow().unwrap();
    assert!((first_time(&forecast.flow) + 3.0).abs() < TIME_TOL);
    let truth = cfg.load_plant_flow(&forecast).unwrap().unwrap();
    assert!((first_time(truth.base()) - (LAG_H - 3.0)).abs() < TIME_TOL);
}
