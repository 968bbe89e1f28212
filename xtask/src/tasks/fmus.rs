//! `cargo xtask fmus`: build the FMU libraries in release mode and pack `dist/*.fmu`.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::catalog::{FMUS, FmuSpec};
use crate::{model_identifier, pack, process, symbols};

/// Builds and packs every FMU of the catalog; returns the archives written.
pub fn run(root: &Path) -> Result<Vec<PathBuf>> {
    let mut build = process::cargo(root);
    build.args(["build", "--release"]);
    for spec in FMUS {
        build.args(["-p", spec.crate_name]);
    }
    process::run(&mut build)?;

    let release = target_dir(root).join("release");
    FMUS.iter()
        .map(|spec| pack_one(root, &release, spec))
        .collect()
}

/// Cargo's target directory, honouring `CARGO_TARGET_DIR` like cargo itself.
fn target_dir(root: &Path) -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) => root.join(dir),
        None => root.join("target"),
    }
}

fn pack_one(root: &Path, release: &Path, spec: &FmuSpec) -> Result<PathBuf> {
    let xml = root.join(spec.xml);
    let text = fs::read_to_string(&xml).with_context(|| {
        format!(
            "{}: cannot read the model description {}",
            spec.name,
            xml.display()
        )
    })?;
    let interfaces = model_identifier::parse(&text, spec.xml)?;
    let library = release.join(spec.lib_file);
    if !library.is_file() {
        anyhow::bail!(
            "{}: {} was not built by `cargo build --release -p {}` (is crate-type cdylib?)",
            spec.name,
            library.display(),
            spec.crate_name
        );
    }
    if !symbols::check(&library, &interfaces).with_context(|| spec.name.to_string())? {
        println!(
            "note: `nm` not found, export check of {} skipped",
            spec.lib_file
        );
    }
    let contents = pack::layout(&xml, &library, &interfaces, &root.join(spec.doc_dir))
        .with_context(|| spec.name.to_string())?;
    let out = root.join("dist").join(format!("{}.fmu", spec.name));
    pack::write_archive(&contents, &out)?;
    println!(
        "wrote {} ({} bytes):",
        out.display(),
        fs::metadata(&out)?.len()
    );
    for name in contents.keys() {
        println!("  {name}");
    }
    Ok(out)
}
