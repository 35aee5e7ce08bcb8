//! Every mission file in `config/missions/` parses and validates against the SITL config.

use flowguide_config::Config;
use flowguide_sitl::mission_run::MissionFile;

#[test]
fn every_mission_file_is_valid() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let cfg = Config::from_toml_str(
        &std::fs::read_to_string(root.join("config/sitl.toml")).unwrap(),
        "sitl.toml",
    )
    .unwrap();
    // The gulf missions fly config/sitl-gulf.toml over a small synthetic file.
    let dir = tempfile::tempdir().unwrap();
    let gulf_file = dir.path().join("gulf.nc");
    let spec = flowguide_netcdf::synth::SynthSpec {
        nx: 60,
        ny: 44,
        frames: 20,
        hours_per_frame: 1.0,
        depths: vec![0.0],
        start: flowguide_core::frames::UtcTime::parse("2024-01-01").unwrap(),
    };
    flowguide_netcdf::synth::write(&spec, &gulf_file, &mut |_| {}).unwrap();
    let gulf = Config::from_toml_str(
        &std::fs::read_to_string(root.join("config/sitl-gulf.toml"))
            .unwrap()
            .replace("out/gulf.nc", gulf_file.to_str().unwrap()),
        "sitl-gulf.toml",
    )
    .unwrap();
    let mut seen = 0;
    for e in std::fs::read_dir(root.join("config/missions")).unwrap() {
        let p = e.unwrap().path();
        let m = MissionFile::from_toml_str(&std::fs::read_to_string(&p).unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let name = p.file_name().unwrap().to_string_lossy();
        let against = if name.starts_with("gulf-") {
            &gulf
        } else {
            &cfg
        };
        m.validate(against)
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        seen += 1;
    }
    assert!(seen >= 1);
}

#[test]
fn bad_missions_name_the_field() {
    let cfg = Config::default();
    let m = MissionFile::from_toml_str(
        "duration = 10\n[[item]]\ncommand = \"waypoint\"\nmodel = [3.0, 0.5]\n",
    )
    .unwrap();
    assert_eq!(m.validate(&cfg).unwrap_err().field, "item[0].model");
    let m = MissionFile::from_toml_str(
        "duration = 10\n[[item]]\ncommand = \"land\"\nmodel = [1, 0.5]\n",
    )
    .unwrap();
    assert_eq!(m.validate(&cfg).unwrap_err().field, "item[0].command");
    assert!(MissionFile::from_toml_str("duration = 1\nitems = []\n").is_err());
}
