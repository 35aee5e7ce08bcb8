//! One frame of a gridded file read through the NetCDF reader (both velocity components,
//! unpacked and rotated into the model frame): the cost the flow pays each time its window
//! moves to a new frame.
//!
//! The files are named by `FLOWGUIDE_FRAME_FILES` (comma-separated paths), so that two builds
//! of the reader can be timed on the same files; without it a Gulf-sized synthetic file
//! (1000 x 800 nodes, 8 frames, HYCOM's layout) is written to a temporary directory.
//! Run: `cargo bench --profile ci --bench frame_read`.

use std::path::PathBuf;

use criterion::{black_box, criterion_group, criterion_main, Criterion};

use flowguide_core::frames::{ModelFrame, UtcTime};
use flowguide_netcdf::synth::{self, SynthSpec};
use flowguide_netcdf::GriddedSpec;

fn files(dir: &std::path::Path) -> Vec<PathBuf> {
    if let Ok(list) = std::env::var("FLOWGUIDE_FRAME_FILES") {
        return list.split(',').map(PathBuf::from).collect();
    }
    let path = dir.join("gulf.nc");
    let spec = SynthSpec {
        nx: 1000,
        ny: 800,
        frames: 8,
        hours_per_frame: 1.0,
        depths: vec![0.0],
        start: UtcTime::parse("2024-01-01").unwrap(),
    };
    synth::write(&spec, &path, &mut |_| {}).unwrap();
    vec![path]
}

fn benches(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let frames = ModelFrame {
        len_scale_m: 10_000.0,
        time_scale_s: 3600.0,
        origin_lat: 24.5,
        origin_lon: -89.0,
        ..ModelFrame::default()
    };
    let mut g = c.benchmark_group("frame_read");
    g.sample_size(20);
    for path in files(dir.path()) {
        let opened = flowguide_netcdf::open(&GriddedSpec::for_file(&path), &frames, None).unwrap();
        let (n, nt) = (opened.info.nx * opened.info.ny, opened.info.frames);
        let (mut u, mut v) = (vec![0.0f32; n], vec![0.0f32; n]);
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        g.bench_function(name, |b| {
            let mut k = 0;
            b.iter(|| {
                k = (k + 1) % nt;
                opened.source.read(k, &mut u, &mut v).unwrap();
                black_box(u[n / 2])
            })
        });
    }
    g.finish();
}

criterion_group!(frame_read, benches);
criterion_main!(frame_read);
