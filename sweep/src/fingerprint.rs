//! What decides a sweep's runs, recorded in `sweep.json` so that `sweep merge` combines only
//! shards that ran the same experiment: the spec's and the experiment files' contents, every
//! option that changes a run, each FMU's contents and the experiment as resolved from them.
//!
//! Only contents count, never where they were read from (cluster nodes may hold the FMUs at
//! other paths), and nothing that differs between the shards of one sweep (shard number,
//! output directory, times) is in it.

use anyhow::{Context, Result};
use experiment::Config;
use experiment::RunOptions;
use experiment::Source;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};

fn hex(hash: Sha256) -> String {
    hash.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The SHA-256 of `bytes`, in hex.
pub fn sha256(bytes: &[u8]) -> String {
    let mut h = Sha256::new();
    h.update(bytes);
    hex(h)
}

fn feed_file(h: &mut Sha256, path: &Path) -> Result<()> {
    let mut f = std::fs::File::open(path).with_context(|| format!("hashing {}", path.display()))?;
    let mut buf = vec![0u8; 64 << 10];
    loop {
        let n = f
            .read(&mut buf)
            .with_context(|| format!("hashing {}", path.display()))?;
        if n == 0 {
            return Ok(());
        }
        h.update(&buf[..n]);
    }
}

/// The files under `dir`, by their path relative to it (sorted by the caller: the order of
/// the directory's entries on disk does not count). A symlink is followed, to a depth that
/// stops a loop.
fn files_under(dir: &Path, rel: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
    let here = dir.join(rel);
    if rel.components().count() > 64 {
        anyhow::bail!(
            "hashing {}: nested more than 64 directories deep (a symlink loop?)",
            here.display()
        );
    }
    for e in std::fs::read_dir(&here).with_context(|| format!("hashing {}", here.display()))? {
        let e = e.with_context(|| format!("hashing {}", here.display()))?;
        let r = rel.join(e.file_name());
        if dir.join(&r).is_dir() {
            files_under(dir, &r, out)?;
        } else {
            out.push(r);
        }
    }
    Ok(())
}

/// The SHA-256 of a file's contents, or of a directory's files (each one's relative path,
/// length and contents, in path order): an unpacked FMU hashes the same wherever it lies.
pub fn sha256_path(path: &Path) -> Result<String> {
    let mut h = Sha256::new();
    if path.is_dir() {
        let mut files = Vec::new();
        files_under(path, Path::new(""), &mut files)?;
        files.sort();
        for rel in files {
            let full = path.join(&rel);
            let len = std::fs::metadata(&full)
                .with_context(|| format!("hashing {}", full.display()))?
                .len();
            h.update(rel.to_string_lossy().replace('\\', "/").as_bytes());
            h.update([0]);
            h.update(len.to_le_bytes());
            feed_file(&mut h, &full)?;
        }
    } else {
        feed_file(&mut h, path)?;
    }
    Ok(hex(h))
}

/// Feeds formatted text to a hash without building it first (an input table can be large).
struct HashWriter<'a>(&'a mut Sha256);

impl std::fmt::Write for HashWriter<'_> {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.0.update(s.as_bytes());
        Ok(())
    }
}

const RESOLVED: &str = "the resolved experiment";

/// Everything that decides a sweep's runs; equal for every shard of one sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fingerprint {
    /// The program that ran it (`hil-runner 0.1.0`).
    pub tool: String,
    /// SHA-256 of the spec file.
    pub spec_sha256: String,
    /// SHA-256 of the experiment file (`--config` or the spec's `config`), if one was used.
    pub config_sha256: Option<String>,
    /// SHA-256 of the SSP package or SSD file (`--ssp` or the spec's `ssp`), if one was used.
    pub ssp_sha256: Option<String>,
    /// The command line's `--stop` (else the spec's or the experiment's stop time).
    pub stop: Option<f64>,
    /// The command line's `--step` \[s\].
    pub step: Option<f64>,
    /// Every `--set`, as given and in order (a later one wins).
    pub sets: Vec<String>,
    /// SHA-256 of the `--params` file.
    pub params_sha256: Option<String>,
    /// SHA-256 of the `--input` file.
    pub input_sha256: Option<String>,
    /// The command line's `--mismatch` (the built-in loop's plant-parameter mismatch).
    pub mismatch: Option<f64>,
    /// The command line's `--interface` (`cs` or `me`).
    pub interface: Option<String>,
    /// The command line's `--order` (`gauss-seidel` or `jacobi`).
    pub order: Option<String>,
    /// The command line's `--preset` (a controller preset of the built-in loop).
    pub preset: Option<String>,
    /// Per instance, the SHA-256 of its FMU (the archive, or an unpacked one's files).
    pub fmus: BTreeMap<String, String>,
    /// SHA-256 of the experiment as the runs start from it: the configuration after every
    /// option, with each FMU path replaced by its contents' hash, and the stop time, step,
    /// order and start values. It also covers what the files above read in turn (an SSD's
    /// parameter sets).
    pub experiment_sha256: String,
}

impl Fingerprint {
    /// The fingerprint of a sweep of `cfg` and `opts`, resolved from `spec_sha256`, the
    /// command line `args`, and the base experiment files `config` or `ssp`. Returns the FMU
    /// paths beside it (what `sweep.json` records for reading, never compares).
    pub fn new(
        spec_sha256: &str,
        args: &Source,
        config: Option<&Path>,
        ssp: Option<&Path>,
        cfg: &Config,
        opts: &RunOptions,
    ) -> Result<(Fingerprint, BTreeMap<String, String>)> {
        let hash = |p: Option<&Path>| p.map(sha256_path).transpose();
        let mut by_path: BTreeMap<&Path, String> = BTreeMap::new();
        let mut fmus = BTreeMap::new();
        let mut paths = BTreeMap::new();
        let mut resolved = cfg.clone();
        // An input file's path names its tables in messages only: its contents are hashed.
        for s in &mut resolved.signals {
            s.origin = None;
        }
        for (instance, entry) in &cfg.fmus {
            let digest = match by_path.get(entry.path.as_path()) {
                Some(d) => d.clone(),
                None => {
                    let d = sha256_path(&entry.path)?;
                    by_path.insert(&entry.path, d.clone());
                    d
                }
            };
            if let Some(e) = resolved.fmus.get_mut(instance) {
                e.path = PathBuf::from(&digest);
            }
            fmus.insert(instance.clone(), digest);
            // An FMU of an SSP package: named inside the package, not in its scratch copy.
            let shown = match (ssp, opts.resources.as_deref()) {
                (Some(ssp), Some(dir)) => entry
                    .path
                    .strip_prefix(dir.path())
                    .ok()
                    .map(|rel| format!("{}!{}", ssp.display(), rel.display())),
                _ => None,
            };
            paths.insert(
                instance.clone(),
                shown.unwrap_or_else(|| entry.path.display().to_string()),
            );
        }
        let mut h = Sha256::new();
        std::fmt::write(
            &mut HashWriter(&mut h),
            format_args!(
                "{resolved:?}\n{:?}\n{:?}\n{:?}\n{:?}",
                opts.stop, opts.step, opts.order, opts.sets
            ),
        )
        .expect("hashing never fails");
        let fingerprint = Fingerprint {
            tool: format!("hil-runner {}", env!("CARGO_PKG_VERSION")),
            spec_sha256: spec_sha256.to_string(),
            config_sha256: hash(config)?,
            ssp_sha256: hash(ssp)?,
            stop: args.stop,
            step: args.step,
            sets: args.sets.clone(),
            params_sha256: hash(args.params.as_deref())?,
            input_sha256: hash(args.input.as_deref())?,
            mismatch: args.mismatch,
            interface: args.interface.clone(),
            order: args.order.clone(),
            preset: args.preset.clone(),
            fmus,
            experiment_sha256: hex(h),
        };
        Ok((fingerprint, paths))
    }

    /// Each part that decides the runs, as (what, how this sweep has it): the text says the
    /// value where it is readable and the hash where it is a file's contents.
    fn parts(&self) -> Vec<(String, String)> {
        let opt = |flag: &str, v: Option<String>, otherwise: &str| match v {
            Some(v) => format!("{flag} {v}"),
            None => format!("no {flag} ({otherwise})"),
        };
        let file = |what: &str, h: &Option<String>, none: &str| match h {
            Some(h) => format!("{what} of SHA-256 {h}"),
            None => none.to_string(),
        };
        let mut parts = vec![
            ("the program".into(), self.tool.clone()),
            (
                "the spec file".into(),
                format!("a spec file of SHA-256 {}", self.spec_sha256),
            ),
            (
                "the experiment file".into(),
                file(
                    "an experiment file",
                    &self.config_sha256,
                    "no experiment file",
                ),
            ),
            (
                "the SSP".into(),
                file("an SSP package or SSD", &self.ssp_sha256, "no SSP"),
            ),
            (
                "--stop".into(),
                opt(
                    "--stop",
                    self.stop.map(|v| v.to_string()),
                    "the spec's or the experiment's stop time",
                ),
            ),
            (
                "--step".into(),
                opt(
                    "--step",
                    self.step.map(|v| v.to_string()),
                    "the experiment's step",
                ),
            ),
            (
                "--set".into(),
                if self.sets.is_empty() {
                    "no --set".into()
                } else {
                    self.sets
                        .iter()
                        .map(|s| format!("--set {s}"))
                        .collect::<Vec<_>>()
                        .join(" ")
                },
            ),
            (
                "--params".into(),
                file("--params", &self.params_sha256, "no --params"),
            ),
            (
                "--input".into(),
                file("--input", &self.input_sha256, "no --input"),
            ),
            (
                "--mismatch".into(),
                opt(
                    "--mismatch",
                    self.mismatch.map(|v| v.to_string()),
                    "the experiment's plant parameters",
                ),
            ),
            (
                "--interface".into(),
                opt(
                    "--interface",
                    self.interface.clone(),
                    "the experiment's interface",
                ),
            ),
            (
                "--order".into(),
                opt("--order", self.order.clone(), "the experiment's order"),
            ),
            (
                "--preset".into(),
                opt("--preset", self.preset.clone(), "the experiment's tuning"),
            ),
        ];
        for (instance, h) in &self.fmus {
            parts.push((
                format!("FMU as '{instance}'"),
                format!("an FMU of SHA-256 {h} as '{instance}'"),
            ));
        }
        parts.push((
            RESOLVED.into(),
            format!(
                "the experiment resolved to SHA-256 {}",
                self.experiment_sha256
            ),
        ));
        parts
    }

    /// Where `other` (of shard `b`) differs from this (of shard `a`), one sentence each; empty
    /// when they are one sweep's.
    pub fn differences(&self, a: &str, other: &Fingerprint, b: &str) -> Vec<String> {
        let mine = self.parts();
        let theirs = other.parts();
        let find = |parts: &[(String, String)], key: &str| {
            parts.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone())
        };
        let mut keys: Vec<&str> = mine.iter().map(|(k, _)| k.as_str()).collect();
        for (k, _) in &theirs {
            if !keys.contains(&k.as_str()) {
                keys.push(k);
            }
        }
        let mut out = Vec::new();
        for key in keys {
            let missing = || format!("no {key}");
            let (x, y) = (
                find(&mine, key).unwrap_or_else(missing),
                find(&theirs, key).unwrap_or_else(missing),
            );
            if x != y {
                out.push((key, format!("{b} was run with {y}, {a} with {x}")));
            }
        }
        // The resolved experiment differs whenever a part above does: named only alone, it
        // is a file those read in turn (an SSD's parameter set) that changed.
        match out.as_slice() {
            [(key, d)] if *key == RESOLVED => vec![format!(
                "{d} (from the same files and options: a file they read, such as an SSD's \
                 parameter set, differs)"
            )],
            _ => out
                .into_iter()
                .filter(|(k, _)| *k != RESOLVED)
                .map(|(_, d)| d)
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hashes_are_sha256_and_a_directory_hashes_its_files_wherever_it_lies() {
        // FIPS 180-2, appendix B.1.
        assert_eq!(
            sha256(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        let t = tempfile::tempdir().unwrap();
        let file = t.path().join("f");
        std::fs::write(&file, b"abc").unwrap();
        assert_eq!(sha256_path(&file).unwrap(), sha256(b"abc"));
        let tree = |root: &Path, model: &[u8]| {
            std::fs::create_dir_all(root.join("binaries/linux64")).unwrap();
            std::fs::write(root.join("modelDescription.xml"), model).unwrap();
            std::fs::write(root.join("binaries/linux64/m.so"), b"\x7fELF").unwrap();
        };
        tree(&t.path().join("a"), b"<fmiModelDescription/>");
        tree(&t.path().join("elsewhere/b"), b"<fmiModelDescription/>");
        tree(&t.path().join("c"), b"<fmiModelDescription />");
        let [a, b, c] = ["a", "elsewhere/b", "c"].map(|d| sha256_path(&t.path().join(d)).unwrap());
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    fn base() -> Fingerprint {
        Fingerprint {
            tool: "hil-runner 0.1.0".into(),
            spec_sha256: sha256(b"spread = 0.3"),
            config_sha256: None,
            ssp_sha256: None,
            stop: None,
            step: None,
            sets: vec![],
            params_sha256: None,
            input_sha256: None,
            mismatch: None,
            interface: None,
            order: None,
            preset: None,
            fmus: [("plant".to_string(), sha256(b"plant"))].into(),
            experiment_sha256: sha256(b"resolved"),
        }
    }

    #[test]
    fn differences_name_the_option_and_both_values() {
        let a = base();
        assert!(a.differences("s0", &a.clone(), "s1").is_empty());
        let mut b = base();
        b.stop = Some(0.6);
        b.sets = vec!["plant.tau_g=0.09".into()];
        b.experiment_sha256 = sha256(b"other");
        assert_eq!(
            a.differences("s0", &b, "s1"),
            [
                "s1 was run with --stop 0.6, s0 with no --stop (the spec's or the experiment's \
                 stop time)",
                "s1 was run with --set plant.tau_g=0.09, s0 with no --set",
            ]
        );
        let mut c = base();
        c.spec_sha256 = sha256(b"spread = 0.2");
        c.fmus.insert("plant".into(), sha256(b"rebuilt"));
        let d = a.differences("s0", &c, "s1");
        assert_eq!(d.len(), 2, "{d:?}");
        assert!(d[0].starts_with(&format!(
            "s1 was run with a spec file of SHA-256 {}, s0 with a spec file of SHA-256 {}",
            sha256(b"spread = 0.2"),
            sha256(b"spread = 0.3")
        )));
        assert!(d[1].contains("an FMU of SHA-256"), "{d:?}");
        // Only what the files read in turn differs: said so.
        let mut e = base();
        e.experiment_sha256 = sha256(b"other");
        let d = a.differences("s0", &e, "s1");
        assert_eq!(d.len(), 1);
        assert!(d[0].contains("a file they read"), "{d:?}");
    }
}
