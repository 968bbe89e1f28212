//! Embeds the live view's third-party code: uPlot, installed from the npm registry at the
//! version and integrity `web/package-lock.json` pins (`scripts/bootstrap.sh` runs `npm ci`
//! there). The files compiled in are checked against their SHA-256 here, so a changed
//! `node_modules` cannot slip into the binary.

use sha2::{Digest, Sha256};
use std::path::Path;

/// The files served, with the SHA-256 of uplot@1.6.32's published copies.
const FILES: [(&str, &str); 3] = [
    (
        "dist/uPlot.iife.min.js",
        "19c8d4c6ad88929a79f4ae49d6f7161566dfd0ba3d15cc495e974f787eb78f1f",
    ),
    (
        "dist/uPlot.min.css",
        "df630c6a8d6f8eeaff264b50f73ce5b114f646ffd9a0bb74f049b0a00135fa04",
    ),
    (
        "LICENSE",
        "8f989229699b4fe2f1a0432d0e9edc338a8a911e250e2d1b01ecd770a5f5b1bd",
    ),
];

fn main() {
    let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let web = Path::new(&manifest).join("web");
    let package = web.join("node_modules/uplot");
    let out = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
    println!("cargo:rerun-if-changed=web/package-lock.json");
    for (file, want) in FILES {
        let path = package.join(file);
        println!("cargo:rerun-if-changed={}", path.display());
        let bytes = std::fs::read(&path).unwrap_or_else(|e| {
            panic!(
                "\n\nhil-runner: the live view's uPlot is not installed ({}: {e}).\n\
                 Run `scripts/bootstrap.sh --rust-only` (it runs `npm ci` in live/web, \
                 installing uplot@1.6.32 from the npm registry as web/package-lock.json pins it), \
                 or `cargo xtask fmus`, which runs it.\n\n",
                path.display()
            )
        });
        let got: String = Sha256::digest(&bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        assert!(
            got == want,
            "\n\nhil-runner: {} has SHA-256 {got}, not uplot@1.6.32's {want}: reinstall it with \
             `scripts/bootstrap.sh --rust-only`.\n\n",
            path.display()
        );
        let name = Path::new(file).file_name().expect("a file name");
        std::fs::write(Path::new(&out).join(name), bytes).expect("writing into OUT_DIR");
    }
}
