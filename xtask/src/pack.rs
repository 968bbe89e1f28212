//! Writes an FMU archive. The zip is deterministic — entries sorted by name, a fixed timestamp,
//! fixed permissions — so the same inputs always give the same bytes and an unchanged FMU never
//! looks changed to a checksum or a cache.

use std::collections::BTreeMap;
use std::fs;
use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

use crate::model_identifier::Interfaces;

/// Where each archive entry comes from: archive name → file on disk.
pub type Contents = BTreeMap<String, PathBuf>;

/// The platform folder of x86-64 Linux binaries in an FMI 2.0 archive.
pub const FMI2_PLATFORM: &str = "linux64";
/// The same in an FMI 3.0 archive (its platform tuple, §2.5.1.4).
pub const FMI3_PLATFORM: &str = "x86_64-linux";

/// The archive layout: `modelDescription.xml`, the library once per model identifier under
/// `binaries/<platform>/`, and the whole documentation directory (which must hold `index.html`).
pub fn layout(
    xml: &Path,
    library: &Path,
    interfaces: &Interfaces,
    doc_dir: &Path,
    platform: &str,
) -> Result<Contents> {
    let mut contents = Contents::new();
    contents.insert("modelDescription.xml".into(), xml.to_path_buf());
    for id in interfaces.identifiers() {
        contents.insert(
            format!("binaries/{platform}/{id}.so"),
            library.to_path_buf(),
        );
    }
    let index = doc_dir.join("index.html");
    if !index.is_file() {
        bail!(
            "{} is missing: every FMU ships documentation/index.html (write it, then pack again)",
            index.display()
        );
    }
    for file in files_below(doc_dir)? {
        let relative = file.strip_prefix(doc_dir).unwrap_or(&file);
        let name = relative
            .components()
            .map(|c| c.as_os_str().to_string_lossy())
            .collect::<Vec<_>>()
            .join("/");
        contents.insert(format!("documentation/{name}"), file);
    }
    Ok(contents)
}

/// Every regular file below `dir`, recursively, in sorted order.
fn files_below(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut found = Vec::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(current) = pending.pop() {
        let entries =
            fs::read_dir(&current).with_context(|| format!("reading {}", current.display()))?;
        for entry in entries {
            let path = entry
                .with_context(|| format!("reading {}", current.display()))?
                .path();
            if path.is_dir() {
                pending.push(path);
            } else if path.is_file() {
                found.push(path);
            }
        }
    }
    found.sort();
    Ok(found)
}

/// Zips `contents` into `out` (written to a temporary file first, then renamed, so a failed
/// pack never leaves a truncated FMU behind).
pub fn write_archive(contents: &Contents, out: &Path) -> Result<()> {
    let bytes = archive_bytes(contents)?;
    if let Some(dir) = out.parent() {
        fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let partial = out.with_extension("fmu.partial");
    fs::write(&partial, &bytes).with_context(|| format!("writing {}", partial.display()))?;
    fs::rename(&partial, out).with_context(|| format!("renaming to {}", out.display()))?;
    Ok(())
}

fn archive_bytes(contents: &Contents) -> Result<Vec<u8>> {
    let mut zip = ZipWriter::new(Cursor::new(Vec::new()));
    for (name, source) in contents {
        let data = fs::read(source).with_context(|| format!("reading {}", source.display()))?;
        let mode = if name.ends_with(".so") { 0o755 } else { 0o644 };
        let options = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .last_modified_time(DateTime::DEFAULT)
            .unix_permissions(mode);
        zip.start_file(name.as_str(), options)
            .with_context(|| format!("adding {name}"))?;
        zip.write_all(&data)
            .with_context(|| format!("adding {name}"))?;
    }
    Ok(zip.finish().context("finishing the zip")?.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    /// A scratch directory unique to one test, removed at the end.
    struct Scratch(PathBuf);

    impl Scratch {
        fn new(tag: &str) -> Self {
            let dir = std::env::temp_dir().join(format!("xtask-pack-{tag}-{}", std::process::id()));
            let _ = fs::remove_dir_all(&dir);
            fs::create_dir_all(&dir).unwrap();
            Scratch(dir)
        }
        fn file(&self, rel: &str, text: &str) -> PathBuf {
            let path = self.0.join(rel);
            fs::create_dir_all(path.parent().unwrap()).unwrap();
            fs::write(&path, text).unwrap();
            path
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    fn interfaces(cs: &str, me: Option<&str>) -> Interfaces {
        Interfaces {
            co_simulation: Some(cs.into()),
            model_exchange: me.map(Into::into),
        }
    }

    #[test]
    fn layout_follows_the_fmi_directory_structure() {
        let s = Scratch::new("layout");
        let xml = s.file("md.xml", "<xml/>");
        let lib = s.file("libx.so", "ELF");
        s.file("doc/index.html", "<html/>");
        s.file("doc/plots/step.png", "PNG");
        let contents = layout(
            &xml,
            &lib,
            &interfaces("Plant", Some("PlantME")),
            &s.0.join("doc"),
            FMI2_PLATFORM,
        )
        .unwrap();
        let names: Vec<&str> = contents.keys().map(String::as_str).collect();
        assert_eq!(
            names,
            [
                "binaries/linux64/Plant.so",
                "binaries/linux64/PlantME.so",
                "documentation/index.html",
                "documentation/plots/step.png",
                "modelDescription.xml",
            ]
        );
        assert!(!names.iter().any(|n| n.starts_with("sources/")));
    }

    #[test]
    fn missing_index_html_is_a_clear_error() {
        let s = Scratch::new("noindex");
        let xml = s.file("md.xml", "<xml/>");
        let lib = s.file("libx.so", "ELF");
        s.file("doc/readme.txt", "text");
        let err = layout(
            &xml,
            &lib,
            &interfaces("P", None),
            &s.0.join("doc"),
            FMI3_PLATFORM,
        )
        .unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("index.html") && msg.contains("doc"), "{msg}");
    }

    #[test]
    fn archive_is_deterministic_and_readable() {
        let s = Scratch::new("zip");
        let contents: Contents = [
            (
                "modelDescription.xml".to_string(),
                s.file("a.xml", "<fmiModelDescription/>"),
            ),
            (
                "binaries/linux64/M.so".to_string(),
                s.file("lib.so", "\x7fELF payload"),
            ),
        ]
        .into_iter()
        .collect();
        let first = archive_bytes(&contents).unwrap();
        // A new mtime on a source must not change the archive.
        let past =
            std::time::SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(1_000_000_000);
        fs::File::options()
            .write(true)
            .open(s.0.join("a.xml"))
            .unwrap()
            .set_modified(past)
            .unwrap();
        let second = archive_bytes(&contents).unwrap();
        assert_eq!(first, second);

        let mut archive = zip::ZipArchive::new(Cursor::new(first)).unwrap();
        assert_eq!(archive.len(), 2);
        let mut so = archive.by_name("binaries/linux64/M.so").unwrap();
        assert_eq!(so.last_modified(), Some(DateTime::DEFAULT));
        assert_eq!(so.unix_mode().map(|m| m & 0o777), Some(0o755));
        let mut text = String::new();
        so.read_to_string(&mut text).unwrap();
        assert_eq!(text, "\x7fELF payload");
        drop(so);
        // Central directory order is the sorted order.
        let order: Vec<String> = (0..archive.len())
            .map(|i| archive.by_index(i).unwrap().name().unwrap().into_owned())
            .collect();
        assert_eq!(order, ["binaries/linux64/M.so", "modelDescription.xml"]);
    }
}
