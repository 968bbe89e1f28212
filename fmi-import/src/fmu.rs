//! [`Fmu`]: an FMU on disk, unpacked, described and with its libraries loaded and checked.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::cs::CsUnit;
use crate::error::ImportError;
use crate::fmi3::{self, Shared3};
use crate::library::{Library, Needs, library_relpath};
use crate::loaded::{Extraction, LIVE_EXTRACTIONS, Shared, VrSet};
use crate::me::MeUnit;
use crate::model_info::ModelInfo;
use crate::unit::{CoSimUnit, Interface, UnitOptions};
use fmi_schema::{self as model_description, Description, ParseError};

/// A model description of either version.
enum Described {
    V2(Box<Description>),
    V3(Box<fmi_schema::fmi3::Description>),
}

impl Described {
    fn into_info(self) -> ModelInfo {
        match self {
            Described::V2(d) => d.info,
            Described::V3(d) => d.info,
        }
    }
}

/// What a loaded FMU of either version shares with its instances.
enum Inner {
    V2(Arc<Shared>),
    V3(Arc<Shared3>),
}

pub(crate) const MODEL_DESCRIPTION: &str = "modelDescription.xml";

/// A loaded FMU: a `.fmu` archive (unpacked to a temporary directory it owns) or an already
/// unpacked FMU directory. Instances keep what they need alive, so the `Fmu` may be dropped
/// before them. `Send + Sync`: one `Fmu` can serve instances on several threads.
pub struct Fmu {
    inner: Inner,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("path", &self.path())
            .field("model_name", &self.info().model_name)
            .finish()
    }
}

impl Fmu {
    /// Loads a `.fmu` file or an unpacked FMU directory: reads `modelDescription.xml`, loads
    /// `binaries/<platform>/<modelIdentifier>.so` of each declared interface and checks the
    /// library exports the functions the importer calls.
    pub fn load(path: impl AsRef<Path>) -> Result<Fmu, ImportError> {
        let path = path.as_ref().to_owned();
        let io = |cause| ImportError::Io {
            path: path.clone(),
            cause,
        };
        let meta = fs::metadata(&path).map_err(io)?;
        let (root, unpacked, desc) = if meta.is_dir() {
            let desc = describe(&path, read_from_directory(&path, &path)?)?;
            (path.clone(), None, desc)
        } else {
            // The description first, straight from the archive: it says which binary to take.
            let desc = describe(&path, read_from_archive(&path)?)?;
            let dir = match &desc {
                Described::V2(d) => unpack(&path, &d.info)?,
                Described::V3(d) => {
                    unpack_archive(&path, &|name| fmi3::needed(name, &d.info), "fmi-import-")?
                }
            };
            if let Ok(mut live) = LIVE_EXTRACTIONS.lock() {
                live.push(dir.path().to_owned());
            }
            (dir.path().to_owned(), Some(Extraction(dir)), desc)
        };
        let desc = match desc {
            Described::V2(d) => *d,
            Described::V3(d) => {
                let shared = fmi3::load(path, root, *d, unpacked)?;
                return Ok(Fmu {
                    inner: Inner::V3(Arc::new(shared)),
                });
            }
        };
        let info = &desc.info;

        let (cs_lib, me_lib) = load_libraries(&path, &root, info)?;
        let vrs = VrSet::new(info.variables.iter().map(|v| (v.ty.value_kind(), v.vr)));
        Ok(Fmu {
            inner: Inner::V2(Arc::new(Shared {
                path,
                root,
                desc,
                vrs,
                cs_lib,
                me_lib,
                _unpacked: unpacked,
            })),
        })
    }

    pub fn info(&self) -> &ModelInfo {
        match &self.inner {
            Inner::V2(s) => &s.desc.info,
            Inner::V3(s) => &s.desc.info,
        }
    }

    /// The FMI 3.0 model description as declared (types, arrays, clocks), for an FMI 3.0 FMU.
    pub fn fmi3_description(&self) -> Option<&fmi_schema::fmi3::Description> {
        match &self.inner {
            Inner::V2(_) => None,
            Inner::V3(s) => Some(&s.desc),
        }
    }

    /// The FMI 3.0 model description of a `.fmu` archive or FMU directory, read without
    /// loading it; `None` for an FMI 2.0 FMU. What `hil-runner info` shows of FMI 3.0 types.
    pub fn read_fmi3_description(
        path: impl AsRef<Path>,
    ) -> Result<Option<fmi_schema::fmi3::Description>, ImportError> {
        let path = path.as_ref();
        let xml = read_xml(path)?;
        Ok(match describe(path, xml)? {
            Described::V2(_) => None,
            Described::V3(d) => Some(*d),
        })
    }

    /// The model description of a `.fmu` archive or an FMU directory, read without unpacking
    /// the archive and without loading any binary (loading a library runs its code): what
    /// `hil-runner info` shows.
    pub fn read_info(path: impl AsRef<Path>) -> Result<ModelInfo, ImportError> {
        let path = path.as_ref();
        let xml = read_xml(path)?;
        Ok(describe(path, xml)?.into_info())
    }

    /// The path the FMU was loaded from.
    pub fn path(&self) -> &Path {
        match &self.inner {
            Inner::V2(s) => &s.path,
            Inner::V3(s) => &s.path,
        }
    }

    /// The unpacked FMU directory (the temporary one for a `.fmu` archive).
    pub fn directory(&self) -> &Path {
        match &self.inner {
            Inner::V2(s) => &s.root,
            Inner::V3(s) => &s.root,
        }
    }

    /// Instantiates the FMU through `interface`. For ModelExchange the unit integrates the
    /// model with the master's own solver (`hybrid-ode`'s Dormand–Prince 4(5)).
    pub fn instantiate(
        &self,
        instance_name: &str,
        interface: Interface,
        opts: &UnitOptions,
    ) -> Result<Box<dyn CoSimUnit>, ImportError> {
        let unit: Box<dyn CoSimUnit> = self.instantiate_send(instance_name, interface, opts)?;
        Ok(unit)
    }

    /// [`Fmu::instantiate`] for a unit that will be moved to another thread (e.g. a real-time
    /// loop). Calls on one unit never overlap (`&mut self`), which FMI 2.0 permits.
    pub fn instantiate_send(
        &self,
        instance_name: &str,
        interface: Interface,
        opts: &UnitOptions,
    ) -> Result<Box<dyn CoSimUnit + Send>, ImportError> {
        let shared = match &self.inner {
            Inner::V2(s) => s,
            Inner::V3(s) => return fmi3::instantiate(s.clone(), instance_name, interface, opts),
        };
        Ok(match interface {
            Interface::CoSimulation => Box::new(CsUnit::new(shared.clone(), instance_name, opts)?),
            Interface::ModelExchange => Box::new(MeUnit::new(shared.clone(), instance_name, opts)?),
        })
    }
}

/// The model description's bytes of a `.fmu` archive or an FMU directory.
fn read_xml(path: &Path) -> Result<Vec<u8>, ImportError> {
    let meta = fs::metadata(path).map_err(|cause| ImportError::Io {
        path: path.to_owned(),
        cause,
    })?;
    if meta.is_dir() {
        read_from_directory(path, path)
    } else {
        read_from_archive(path)
    }
}

/// Largest modelDescription.xml read (far above any real one; a bomb is refused, not read).
const MAX_DESCRIPTION_BYTES: u64 = 64 << 20;

/// `root/modelDescription.xml`; `path` is the FMU the user gave.
pub(crate) fn read_from_directory(path: &Path, root: &Path) -> Result<Vec<u8>, ImportError> {
    let file = root.join(MODEL_DESCRIPTION);
    match fs::metadata(&file) {
        Ok(m) if m.len() > MAX_DESCRIPTION_BYTES => Err(too_big(path, m.len())),
        Ok(_) => fs::read(&file).map_err(|cause| ImportError::Io { path: file, cause }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            Err(ImportError::MissingModelDescription {
                path: path.to_owned(),
            })
        }
        Err(cause) => Err(ImportError::Io { path: file, cause }),
    }
}

/// An error about the archive at `path`.
fn corrupt(path: &Path, reason: String) -> ImportError {
    ImportError::CorruptArchive {
        path: path.to_owned(),
        reason,
    }
}

pub(crate) fn open_archive(path: &Path) -> Result<zip::ZipArchive<fs::File>, ImportError> {
    let file = fs::File::open(path).map_err(|cause| ImportError::Io {
        path: path.to_owned(),
        cause,
    })?;
    zip::ZipArchive::new(file).map_err(|e| corrupt(path, e.to_string()))
}

/// modelDescription.xml straight out of a `.fmu` archive, nothing extracted.
pub(crate) fn read_from_archive(path: &Path) -> Result<Vec<u8>, ImportError> {
    use std::io::Read;
    let corrupt = |reason: String| corrupt(path, reason);
    let mut archive = open_archive(path)?;
    let mut entry = match archive.by_name(MODEL_DESCRIPTION) {
        Ok(entry) => entry,
        Err(zip::result::ZipError::FileNotFound) => {
            return Err(ImportError::MissingModelDescription {
                path: path.to_owned(),
            });
        }
        Err(e) => return Err(corrupt(e.to_string())),
    };
    if entry.size() > MAX_DESCRIPTION_BYTES {
        return Err(too_big(path, entry.size()));
    }
    let mut xml = Vec::new();
    // The declared size may lie: read at most one byte past the limit.
    (&mut entry)
        .take(MAX_DESCRIPTION_BYTES + 1)
        .read_to_end(&mut xml)
        .map_err(|e| corrupt(format!("cannot read {MODEL_DESCRIPTION}: {e}")))?;
    if xml.len() as u64 > MAX_DESCRIPTION_BYTES {
        return Err(too_big(path, xml.len() as u64));
    }
    Ok(xml)
}

fn too_big(path: &Path, size: u64) -> ImportError {
    ImportError::InvalidModelDescription {
        path: path.to_owned(),
        reason: format!(
            "it is {size} bytes, more than this importer's limit of {MAX_DESCRIPTION_BYTES}"
        ),
    }
}

/// Reads a model description from its text, as an FMU of the name `path` would have it
/// (`path` only names it in errors): for a description kept outside an FMU, such as the
/// plant's that the hardware adapter shares.
pub fn read_model_description(path: &Path, xml: &str) -> Result<ModelInfo, ImportError> {
    Ok(describe(path, xml.as_bytes().to_vec())?.into_info())
}

/// Parses the model description read from the FMU at `path`.
fn describe(path: &Path, xml: Vec<u8>) -> Result<Described, ImportError> {
    let invalid = |reason| ImportError::InvalidModelDescription {
        path: path.to_owned(),
        reason,
    };
    let xml = String::from_utf8(xml).map_err(|e| invalid(format!("not UTF-8: {e}")))?;
    let to_import = |e| match e {
        ParseError::Version(version) => ImportError::UnsupportedFmiVersion {
            path: path.to_owned(),
            version,
        },
        ParseError::Invalid(reason) => invalid(reason),
    };
    match model_description::parse(&xml) {
        Ok(d) => Ok(Described::V2(Box::new(d))),
        Err(ParseError::Version(Some(v))) if fmi_schema::fmi3::is_fmi3_version(&v) => {
            fmi_schema::fmi3::parse(&xml)
                .map(|d| Described::V3(Box::new(d)))
                .map_err(to_import)
        }
        Err(e) => Err(to_import(e)),
    }
}

/// Limits of what is extracted from an archive: an FMU is a model, not a file system; a zip bomb
/// (a few KB that inflate to gigabytes) is refused with the limit it broke, before it fills the
/// disk.
#[derive(Debug, Clone, Copy)]
struct Limits {
    entries: usize,
    entry_bytes: u64,
    total_bytes: u64,
}

const LIMITS: Limits = Limits {
    entries: 100_000,
    entry_bytes: 1 << 30,
    total_bytes: 4 << 30,
};

/// Whether the archive entry `name` is needed to run the FMU: its model description, this
/// platform's binaries folder (the model's library and any it loads beside it through
/// `$ORIGIN`, as FMI 2.0 allows), and `resources/`. Documentation, sources and other
/// platforms' binaries stay packed.
fn needed(name: &str, binaries: &[PathBuf]) -> bool {
    name == MODEL_DESCRIPTION
        || name.starts_with("resources/")
        || binaries
            .iter()
            .filter_map(|b| b.parent())
            .any(|folder| Path::new(name).parent() == Some(folder))
}

/// Extracts what running the FMU needs (see [`needed`]) into a fresh temporary directory,
/// within the size and count limits, refusing entries that would land outside it or are
/// symbolic links.
pub(crate) fn unpack(path: &Path, info: &ModelInfo) -> Result<tempfile::TempDir, ImportError> {
    unpack_within(path, info, LIMITS)
}

fn unpack_within(
    path: &Path,
    info: &ModelInfo,
    limits: Limits,
) -> Result<tempfile::TempDir, ImportError> {
    let binaries: Vec<PathBuf> = [&info.cs_model_identifier, &info.me_model_identifier]
        .into_iter()
        .flatten()
        .filter_map(|id| library_relpath(id))
        .collect();
    unpack_filtered(path, &|name| needed(name, &binaries), limits, "fmi-import-")
}

/// Extracts the entries of the zip archive `path` that `keep` accepts into a fresh temporary
/// directory (named `prefix…`), with the limits and refusals of an FMU's extraction: entries
/// outside the folder and symbolic links are refused, sizes are bounded as declared and as
/// inflated. For archives that carry FMUs, such as SSP packages.
pub fn unpack_archive(
    path: &Path,
    keep: &dyn Fn(&str) -> bool,
    prefix: &str,
) -> Result<tempfile::TempDir, ImportError> {
    unpack_filtered(path, keep, LIMITS, prefix)
}

fn unpack_filtered(
    path: &Path,
    keep: &dyn Fn(&str) -> bool,
    limits: Limits,
    prefix: &str,
) -> Result<tempfile::TempDir, ImportError> {
    use std::io::Read;
    let corrupt = |reason: String| corrupt(path, reason);
    let mut archive = open_archive(path)?;
    if archive.len() > limits.entries {
        return Err(corrupt(format!(
            "{} entries, more than this importer's limit of {}",
            archive.len(),
            limits.entries
        )));
    }
    let dir = tempfile::Builder::new()
        .prefix(prefix)
        .tempdir()
        .map_err(|cause| ImportError::Io {
            path: std::env::temp_dir(),
            cause,
        })?;
    let mut total = 0u64;
    for i in 0..archive.len() {
        let mut entry = archive
            .by_index(i)
            .map_err(|e| corrupt(format!("entry #{i}: {e}")))?;
        let name = entry
            .name()
            .map_err(|e| corrupt(format!("entry #{i} has no readable name: {e}")))?
            .into_owned();
        if !keep(&name) || entry.is_dir() {
            continue;
        }
        let Some(rel) = entry.enclosed_name() else {
            return Err(corrupt(format!(
                "entry '{name}' points outside the archive's folder"
            )));
        };
        if entry.is_symlink() {
            return Err(corrupt(format!("entry '{name}' is a symbolic link")));
        }
        if entry.size() > limits.entry_bytes {
            return Err(corrupt(format!(
                "entry '{name}' inflates to {} bytes, more than this importer's limit of {}",
                entry.size(),
                limits.entry_bytes
            )));
        }
        let target = dir.path().join(rel);
        if let Some(parent) = target.parent() {
            fs::create_dir_all(parent).map_err(|cause| ImportError::Io {
                path: parent.to_owned(),
                cause,
            })?;
        }
        let mut out = fs::File::create(&target).map_err(|cause| ImportError::Io {
            path: target.clone(),
            cause,
        })?;
        // The declared size may lie: copy at most one byte past what is left of the limits.
        let room = limits.entry_bytes.min(limits.total_bytes - total);
        let written = std::io::copy(&mut (&mut entry).take(room + 1), &mut out)
            .map_err(|e| corrupt(format!("cannot extract '{name}': {e}")))?;
        if written > room {
            return Err(corrupt(format!(
                "entry '{name}' inflates past this importer's limits ({} bytes an entry, {} in \
                 all)",
                limits.entry_bytes, limits.total_bytes
            )));
        }
        total += written;
        #[cfg(unix)]
        if let Some(mode) = entry.unix_mode() {
            use std::os::unix::fs::PermissionsExt;
            // Keep the execute bits a binary may carry; never more than the owner's.
            let _ = fs::set_permissions(&target, fs::Permissions::from_mode(mode & 0o755));
        }
    }
    Ok(dir)
}

/// The library of one interface, if the FMU declares it.
type LibSlot = Option<Arc<Library>>;

/// Loads the library of each declared interface, once if both share a model identifier.
fn load_libraries(
    fmu: &Path,
    root: &Path,
    info: &ModelInfo,
) -> Result<(LibSlot, LibSlot), ImportError> {
    let relpath = |id: &str| {
        library_relpath(id).ok_or_else(|| ImportError::LoadLibrary {
            fmu: fmu.to_owned(),
            library: PathBuf::from(format!("binaries/?/{id}")),
            reason: format!(
                "FMI 2.0 defines no binaries folder for {}/{}",
                std::env::consts::OS,
                std::env::consts::ARCH
            ),
        })
    };
    let cs_id = info.cs_model_identifier.as_deref();
    let me_id = info.me_model_identifier.as_deref();
    if cs_id.is_some() && cs_id == me_id {
        let id = cs_id.unwrap_or_default();
        let lib = Arc::new(Library::load(
            fmu,
            root,
            &relpath(id)?,
            Needs { cs: true, me: true },
        )?);
        return Ok((Some(lib.clone()), Some(lib)));
    }
    let cs = match cs_id {
        Some(id) => Some(Arc::new(Library::load(
            fmu,
            root,
            &relpath(id)?,
            Needs {
                cs: true,
                me: false,
            },
        )?)),
        None => None,
    };
    let me = match me_id {
        Some(id) => Some(Arc::new(Library::load(
            fmu,
            root,
            &relpath(id)?,
            Needs {
                cs: false,
                me: true,
            },
        )?)),
        None => None,
    };
    Ok((cs, me))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    /// A zip of `(name, bytes)` entries.
    fn archive(dir: &Path, entries: &[(&str, Vec<u8>)]) -> PathBuf {
        let path = dir.join("x.fmu");
        let mut w = zip::ZipWriter::new(fs::File::create(&path).unwrap());
        for (name, bytes) in entries {
            w.start_file(*name, zip::write::SimpleFileOptions::default())
                .unwrap();
            w.write_all(bytes).unwrap();
        }
        w.finish().unwrap();
        path
    }

    fn info_with_id(id: &str) -> ModelInfo {
        ModelInfo {
            model_name: "X".into(),
            guid: "{x}".into(),
            fmi_version: "2.0".into(),
            description: None,
            generation_tool: None,
            cs_model_identifier: Some(id.into()),
            cs_variable_step: false,
            once_per_process: false,
            me_model_identifier: None,
            variables: vec![],
            default_experiment: None,
            n_states: 0,
            n_event_indicators: 0,
            outputs: vec![],
        }
    }

    #[test]
    fn only_what_running_needs_is_extracted() {
        let tmp = tempfile::tempdir().unwrap();
        let so = library_relpath("m").unwrap();
        let so_name = so.to_string_lossy().into_owned();
        let path = archive(
            tmp.path(),
            &[
                (MODEL_DESCRIPTION, b"<x/>".to_vec()),
                (so_name.as_str(), b"ELF".to_vec()),
                ("binaries/linux64/libhelper.so.1", b"ELF".to_vec()),
                ("binaries/win64/m.dll", vec![0; 10]),
                ("documentation/index.html", b"<html/>".to_vec()),
                ("sources/m.c", b"int x;".to_vec()),
                ("resources/table.csv", b"1,2".to_vec()),
            ],
        );
        let dir = unpack(&path, &info_with_id("m")).unwrap();
        let root = dir.path();
        assert!(root.join(MODEL_DESCRIPTION).is_file());
        assert!(root.join(&so).is_file());
        assert!(
            root.join("binaries/linux64/libhelper.so.1").is_file(),
            "a library beside the model's is kept (loaded through $ORIGIN)"
        );
        assert_eq!(fs::read(root.join("resources/table.csv")).unwrap(), b"1,2");
        for skipped in ["binaries/win64", "documentation", "sources"] {
            assert!(!root.join(skipped).exists(), "{skipped} was extracted");
        }
    }

    #[test]
    fn a_bomb_or_an_escape_is_refused_with_the_limit_it_broke() {
        let tmp = tempfile::tempdir().unwrap();
        let limits = Limits {
            entries: 10,
            entry_bytes: 1000,
            total_bytes: 1500,
        };
        let info = info_with_id("m");
        let text =
            |r: Result<tempfile::TempDir, ImportError>| r.map(|_| ()).unwrap_err().to_string();
        // 2000 zero bytes deflate to a few: the declared size is checked, then the bytes.
        let big = archive(tmp.path(), &[("resources/zeros", vec![0; 2000])]);
        let e = text(unpack_within(&big, &info, limits));
        assert!(
            e.contains("'resources/zeros' inflates to 2000 bytes, more than"),
            "{e}"
        );
        let many = archive(
            tmp.path(),
            &[("resources/a", vec![0; 900]), ("resources/b", vec![0; 900])],
        );
        let e = text(unpack_within(&many, &info, limits));
        assert!(
            e.contains("'resources/b' inflates past this importer's limits"),
            "{e}"
        );
        let entries: Vec<(String, Vec<u8>)> = (0..11)
            .map(|i| (format!("resources/{i}"), vec![]))
            .collect();
        let refs: Vec<(&str, Vec<u8>)> = entries
            .iter()
            .map(|(n, b)| (n.as_str(), b.clone()))
            .collect();
        let e = text(unpack_within(&archive(tmp.path(), &refs), &info, limits));
        assert!(
            e.contains("11 entries, more than this importer's limit of 10"),
            "{e}"
        );
        let escape = archive(tmp.path(), &[("resources/../../evil", b"x".to_vec())]);
        let e = text(unpack_within(&escape, &info, limits));
        assert!(e.contains("points outside the archive's folder"), "{e}");
    }
}
