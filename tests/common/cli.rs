//! Running the `flowguide` binary from the tests.

use std::path::Path;
use std::process::{Command, Output, Stdio};

/// `flowguide ARGS...`, waited for.
pub fn flowguide(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flowguide"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .output()
        .expect("flowguide runs")
}

/// Asserts that the command succeeded, showing its stderr if not.
pub fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// `flowguide simulate --config CFG --no-timing --out OUT EXTRA...`, asserted to succeed: the
/// run document it wrote.
pub fn simulate_json(cfg: &Path, extra: &[&str], out: &Path) -> serde_json::Value {
    let mut args = vec![
        "simulate",
        "--config",
        s(cfg),
        "--no-timing",
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    ok(&flowguide(&args));
    serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
}

/// A path as the `&str` an argument list wants.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The synthetic ocean (`flowguide flow synth`, 60 x 44 nodes, `frames` hourly frames) in
/// `dir`, and `config/gulf-synthetic.toml` pointed at it: the config's path.
pub fn synthetic_gulf(dir: &Path, frames: usize) -> std::path::PathBuf {
    let file = dir.join("gulf.nc");
    let n = frames.to_string();
    ok(&flowguide(&[
        "flow",
        "synth",
        "--nx",
        "60",
        "--ny",
        "44",
        "--frames",
        &n,
        "--out",
        s(&file),
    ]));
    let cfg = dir.join("c.toml");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("config/gulf-synthetic.toml"),
    )
    .unwrap()
    .replace("out/gulf.nc", s(&file));
    std::fs::write(&cfg, text).unwrap();
    cfg
}

/// A `.npy` file's bytes (little-endian f64, C order, as `flowguide ftle --out` writes it): its
/// shape and its values.
pub fn read_npy(bytes: &[u8]) -> (Vec<usize>, Vec<f64>) {
    assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(&bytes[10..10 + hlen]).unwrap();
    assert!(header.contains("'descr': '<f8'") && header.contains("'fortran_order': False"));
    let inner = &header[header.find("'shape': (").unwrap() + 10..];
    let inner = &inner[..inner.find(')').unwrap()];
    let shape: Vec<usize> = inner
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| s.trim().parse().unwrap())
        .collect();
    let data: Vec<f64> = bytes[10 + hlen..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(shape.iter().product::<usize>(), data.len());
    (shape, data)
}
