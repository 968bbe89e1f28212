//! [`validate`]: an FMU checked as this importer would load it, every problem at once with
//! its location (`hil-runner validate`): the archive, the model description
//! ([`fmi_schema::validate`]), this platform's binary of each interface, the functions it
//! exports and what `fmi2GetVersion` / `fmi2GetTypesPlatform` answer.

use std::fs;
use std::path::{Path, PathBuf};

use crate::fmu::{MODEL_DESCRIPTION, open_archive, read_from_archive, read_from_directory, unpack};
use crate::library::{Library, Needs, library_relpath, platform_folder};

/// One problem of an FMU: where (`modelDescription.xml:12`, `binaries/linux64/M.so`, the
/// archive) and what.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Finding {
    pub location: String,
    pub message: String,
}

/// What [`validate`] found out about an FMU.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// Every problem, the archive's first, then the model description's by line, then the
    /// binaries'.
    pub problems: Vec<Finding>,
    /// The model's name, interfaces and variable count, when the description could be read.
    pub summary: Option<String>,
}

/// Checks the `.fmu` archive or unpacked FMU directory at `path`. Loading a binary runs its
/// initialisers, as loading the FMU for a run does.
pub fn validate(path: &Path) -> Report {
    let mut report = Report::default();
    let mut say = |location: &str, message: String| {
        report.problems.push(Finding {
            location: location.to_string(),
            message,
        })
    };
    let archive_name = path.display().to_string();
    let meta = match fs::metadata(path) {
        Ok(m) => m,
        Err(e) => {
            say(&archive_name, format!("cannot read it: {e}"));
            return report;
        }
    };
    // The archive's names (FMPy refuses a backslash: the zip format's separator is '/').
    if !meta.is_dir() {
        match open_archive(path) {
            Ok(zip) => {
                for name in zip.file_names().flatten() {
                    if name.contains('\\') {
                        say(
                            &archive_name,
                            format!("the file path \"{name}\" contains a backslash"),
                        );
                    }
                }
            }
            Err(e) => {
                say(&archive_name, e.to_string());
                return report;
            }
        }
    }
    let xml = if meta.is_dir() {
        read_from_directory(path, path)
    } else {
        read_from_archive(path)
    };
    let xml = match xml.map(String::from_utf8) {
        Ok(Ok(xml)) => xml,
        Ok(Err(e)) => {
            say(MODEL_DESCRIPTION, format!("not UTF-8: {e}"));
            return report;
        }
        Err(e) => {
            say(MODEL_DESCRIPTION, e.to_string());
            return report;
        }
    };
    for p in fmi_schema::validate::validate(&xml) {
        let location = if p.line == 0 {
            MODEL_DESCRIPTION.to_string()
        } else {
            format!("{MODEL_DESCRIPTION}:{}", p.line)
        };
        say(&location, p.message);
    }
    // The binaries need a description the importer reads; without one, only whether the
    // model identifiers' libraries are there at all.
    let Ok(desc) = fmi_schema::parse(&xml) else {
        let folder = platform_folder().unwrap_or("?");
        let names: Vec<String> = if meta.is_dir() {
            Vec::new()
        } else {
            open_archive(path)
                .map(|z| z.file_names().flatten().map(|n| n.into_owned()).collect())
                .unwrap_or_default()
        };
        let mut ids: Vec<&str> = xml
            .split("modelIdentifier=\"")
            .skip(1)
            .filter_map(|r| r.split('"').next())
            .collect();
        ids.dedup();
        for id in ids {
            let Some(rel) = library_relpath(id) else {
                continue;
            };
            let rel_text = rel.to_string_lossy().replace('\\', "/");
            let there = if meta.is_dir() {
                path.join(&rel).is_file()
            } else {
                names.contains(&rel_text)
            };
            if !there {
                say(
                    &rel_text,
                    format!(
                        "missing: the FMU has no binary for this platform ({folder}) named after \
                         its modelIdentifier '{id}'"
                    ),
                );
            }
        }
        return report;
    };
    let info = &desc.info;
    let interfaces: Vec<&str> = [
        info.cs_model_identifier.as_ref().map(|_| "CoSimulation"),
        info.me_model_identifier.as_ref().map(|_| "ModelExchange"),
    ]
    .into_iter()
    .flatten()
    .collect();
    report.summary = Some(format!(
        "model '{}', FMI {}, {}, {} variables",
        info.model_name,
        info.fmi_version,
        interfaces.join(" + "),
        info.variables.len()
    ));
    let Some(folder) = platform_folder() else {
        say(
            "binaries",
            format!(
                "FMI 2.0 defines no binaries folder for {}/{}",
                std::env::consts::OS,
                std::env::consts::ARCH
            ),
        );
        return report;
    };
    let (root, _unpacked): (PathBuf, Option<tempfile::TempDir>) = if meta.is_dir() {
        (path.to_owned(), None)
    } else {
        match unpack(path, info) {
            Ok(dir) => (dir.path().to_owned(), Some(dir)),
            Err(e) => {
                say(&archive_name, e.to_string());
                return report;
            }
        }
    };
    // One library per model identifier, with what each interface needs of it.
    let mut libraries: Vec<(String, Needs)> = Vec::new();
    for (id, cs) in [
        (&info.cs_model_identifier, true),
        (&info.me_model_identifier, false),
    ] {
        let Some(id) = id else { continue };
        match libraries.iter_mut().find(|(i, _)| i == id) {
            Some((_, needs)) => {
                needs.cs |= cs;
                needs.me |= !cs;
            }
            None => libraries.push((id.clone(), Needs { cs, me: !cs })),
        }
    }
    for (id, needs) in libraries {
        let Some(rel) = library_relpath(&id) else {
            continue;
        };
        let location = rel.display().to_string();
        if !root.join(&rel).is_file() {
            say(
                &location,
                format!(
                    "missing: the FMU has no binary for this platform ({folder}) named after \
                     its modelIdentifier '{id}'"
                ),
            );
            continue;
        }
        if let Err(e) = Library::load(path, &root, &rel, needs) {
            say(&location, e.to_string());
        }
    }
    report
}
