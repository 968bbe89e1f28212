//! Test fixtures: the probe FMU (built from the workspace's `tests/fixtures/probe/` with the
//! system C compiler), FMU directory copies and zipping.
#![allow(dead_code)]

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// Unpacked probe FMU (ME + CS, model identifier `probe`), built once per test process.
/// `None` (with a note) when no C compiler is available.
pub fn probe_dir() -> Option<&'static Path> {
    static DIR: OnceLock<Option<PathBuf>> = OnceLock::new();
    DIR.get_or_init(|| {
        let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/probe");
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("probe-fmu");
        let _ = fs::remove_dir_all(&dir);
        let bin = dir.join("binaries/linux64");
        fs::create_dir_all(&bin).unwrap();
        fs::copy(
            src.join("modelDescription.xml"),
            dir.join("modelDescription.xml"),
        )
        .unwrap();
        let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
        let out = Command::new(&cc)
            .args(["-shared", "-fPIC", "-O1", "-fvisibility=hidden", "-o"])
            .arg(bin.join("probe.so"))
            .arg(src.join("probe.c"))
            .arg("-lm")
            .output();
        match out {
            Ok(o) if o.status.success() => Some(dir),
            Ok(o) => panic!(
                "compiling the probe FMU failed:\n{}",
                String::from_utf8_lossy(&o.stderr)
            ),
            Err(e) => {
                eprintln!("note: no C compiler ({cc}: {e}); probe FMU tests skipped");
                None
            }
        }
    })
    .as_deref()
}

/// A fresh scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("scratch")
        .join(name);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// Recursively copies an FMU directory.
pub fn copy_dir(src: &Path, dst: &Path) {
    fs::create_dir_all(dst).unwrap();
    for entry in fs::read_dir(src).unwrap() {
        let entry = entry.unwrap();
        let target = dst.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// Zips an FMU directory into `dst` (paths relative to `src`, `/`-separated).
pub fn zip_dir(src: &Path, dst: &Path) {
    fn add(w: &mut zip::ZipWriter<fs::File>, root: &Path, dir: &Path) {
        for entry in fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                add(w, root, &path);
            } else {
                let name = path
                    .strip_prefix(root)
                    .unwrap()
                    .to_string_lossy()
                    .replace('\\', "/");
                w.start_file(name, zip::write::SimpleFileOptions::default())
                    .unwrap();
                w.write_all(&fs::read(&path).unwrap()).unwrap();
            }
        }
    }
    let mut w = zip::ZipWriter::new(fs::File::create(dst).unwrap());
    add(&mut w, src, src);
    w.finish().unwrap();
}

/// Runs `f` with the probe directory, or prints a note and returns when it is unavailable.
pub fn with_probe(f: impl FnOnce(&Path)) {
    match probe_dir() {
        Some(dir) => f(dir),
        None => eprintln!("note: skipped (no probe FMU)"),
    }
}
