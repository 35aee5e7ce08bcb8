//! The build needs cargo alone: no crate in the dependency tree (normal, build and dev
//! dependencies, on every platform, as `cargo metadata` resolves them) declares `links` to a
//! system library, so nothing asks for libnetcdf, HDF5, fontconfig, freetype, expat or a C
//! toolchain. The few `links` keys allowed name no system library: they are listed with why.

#[path = "common/metadata.rs"]
mod metadata;

/// `links` keys that are not a system library, with the reason each is allowed.
const ALLOWED_LINKS: &[(&str, &str)] = &[
    // rayon-core's key only keeps two versions of its global pool out of one build.
    ("rayon-core", "a uniqueness marker, links nothing"),
    // wasm-bindgen's key (wasm targets only) likewise keeps one version per build.
    ("wasm_bindgen", "a uniqueness marker, links nothing"),
];

/// Import-library crates of the Windows targets ship their `.lib` / `.a` inside the crate.
const ALLOWED_LINKS_PREFIX: &[&str] = &["windows_"];

/// Every package of `meta` that declares `links` to something not allowed: (name, links).
fn system_links(meta: &serde_json::Value) -> Vec<(String, String)> {
    meta["packages"]
        .as_array()
        .expect("cargo metadata lists packages")
        .iter()
        .filter_map(|p| {
            let links = p["links"].as_str()?;
            let allowed = ALLOWED_LINKS.iter().any(|(l, _)| *l == links)
                || ALLOWED_LINKS_PREFIX
                    .iter()
                    .any(|pre| links.starts_with(pre));
            (!allowed).then(|| {
                (
                    p["name"].as_str().unwrap_or("?").to_string(),
                    links.to_string(),
                )
            })
        })
        .collect()
}

#[test]
fn no_dependency_links_a_system_library() {
    let meta = metadata::metadata(false);
    let packages = meta["packages"].as_array().unwrap();
    // The check sees the whole tree: the NetCDF reader and the plotting crate are in it.
    for name in ["netcdf-reader", "netcdf3", "plotters", "ab_glyph"] {
        assert!(
            packages.iter().any(|p| p["name"] == name),
            "{name} is not in the tree cargo metadata resolved"
        );
    }
    let bad = system_links(&meta);
    assert!(
        bad.is_empty(),
        "crates declaring `links` to a system library (name, links): {bad:?}"
    );
}

#[test]
fn a_sys_crate_would_be_caught() {
    let meta = serde_json::json!({ "packages": [
        { "name": "netcdf-sys", "links": "netcdf" },
        { "name": "yeslogic-fontconfig-sys", "links": "fontconfig" },
        { "name": "rayon-core", "links": "rayon-core" },
        { "name": "windows_x86_64_gnu", "links": "windows_x86_64_gnu" },
        { "name": "serde", "links": null },
    ]});
    assert_eq!(
        system_links(&meta),
        vec![
            ("netcdf-sys".to_string(), "netcdf".to_string()),
            (
                "yeslogic-fontconfig-sys".to_string(),
                "fontconfig".to_string()
            ),
        ]
    );
}
