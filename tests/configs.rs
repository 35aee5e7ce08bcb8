//! Every file in `config/` parses and validates.

use flowguide_config::Config;

#[test]
fn every_config_file_is_valid() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let cfg = Config::from_toml_str(&text, &path.display().to_string())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        cfg.validate()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        seen += 1;
    }
    assert!(seen >= 1, "no config files found in {}", dir.display());
}

#[test]
fn paper_toml_spells_out_the_defaults() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config/paper.toml");
    let cfg =
        Config::from_toml_str(&std::fs::read_to_string(&path).unwrap(), "paper.toml").unwrap();
    assert_eq!(cfg, Config::default());
}

/// The `.toml` files under `dir`, its subfolders' too.
fn toml_files(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(toml_files(&path));
        } else if path.extension().and_then(|e| e.to_str()) == Some("toml") {
            out.push(path);
        }
    }
    out
}

#[test]
fn every_sweep_file_loads_with_its_base() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config/sweeps");
    let mut seen = 0;
    for path in toml_files(&dir) {
        let sweep = flowguide::cli::sweep::load_sweep(&path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        // Every point's config validates.
        for i in 0..sweep.len() {
            sweep
                .config(&sweep.point(i))
                .unwrap_or_else(|e| panic!("{} point {i}: {e}", path.display()));
        }
        seen += 1;
    }
    assert!(seen >= 1, "no sweep files in {}", dir.display());
}
