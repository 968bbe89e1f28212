//! What a loaded FMU and all its instances share (its unpacked folder, its model description,
//! its libraries), apart from [`Fmu`](crate::Fmu) that builds it: the instances of either
//! interface hold it without depending on the loader.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::library::Library;
use crate::model_info::ValueKind;
use fmi_schema::Description;

/// The value references of each kind, sorted: a membership test is a binary search, cheap
/// enough to run on every value of every call.
#[derive(Debug, Default)]
pub(crate) struct VrSet([Vec<u32>; 4]);

impl VrSet {
    fn slot(kind: ValueKind) -> usize {
        match kind {
            ValueKind::Real => 0,
            ValueKind::Integer => 1,
            ValueKind::Boolean => 2,
            ValueKind::String => 3,
        }
    }

    pub fn new(items: impl IntoIterator<Item = (ValueKind, u32)>) -> Self {
        let mut s = VrSet::default();
        for (kind, vr) in items {
            s.0[Self::slot(kind)].push(vr);
        }
        for v in &mut s.0 {
            v.sort_unstable();
            v.dedup();
        }
        s
    }

    pub fn contains(&self, kind: ValueKind, vr: u32) -> bool {
        self.0[Self::slot(kind)].binary_search(&vr).is_ok()
    }
}

/// What an `Fmu` and all its instances share.
pub(crate) struct Shared {
    /// The path the user gave, for messages.
    pub path: PathBuf,
    /// The unpacked FMU directory.
    pub root: PathBuf,
    pub desc: Description,
    /// `(kind, value reference)` of every variable, to refuse unknown references.
    pub vrs: VrSet,
    // Declared before `_unpacked`: libraries are unloaded before their files are deleted.
    pub cs_lib: Option<Arc<Library>>,
    pub me_lib: Option<Arc<Library>>,
    pub _unpacked: Option<Extraction>,
}

/// An archive's temporary folder, listed in [`extractions`] while it exists.
pub(crate) struct Extraction(pub tempfile::TempDir);

impl Drop for Extraction {
    fn drop(&mut self) {
        if let Ok(mut live) = LIVE_EXTRACTIONS.lock() {
            live.retain(|p| p != self.0.path());
        }
    }
}

pub(crate) static LIVE_EXTRACTIONS: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// The temporary folders of the archives loaded and not yet dropped: what a process that must
/// end at once (an FMU call that never returns) removes on its way out.
pub fn extractions() -> Vec<PathBuf> {
    LIVE_EXTRACTIONS
        .lock()
        .map(|v| v.clone())
        .unwrap_or_default()
}

impl Shared {
    /// `file://` URI of `<root>/resources`, percent-encoded, as `fmi2Instantiate` expects.
    pub fn resource_uri(&self) -> String {
        let dir = self.root.join("resources");
        let dir = std::path::absolute(&dir).unwrap_or(dir);
        file_uri(&dir)
    }
}

pub(crate) fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    let text = path.to_string_lossy();
    if !text.starts_with('/') {
        uri.push('/'); // Windows drive paths: file:///C:/...
    }
    for byte in text.replace('\\', "/").bytes() {
        if byte.is_ascii_alphanumeric() || b"/-._~:".contains(&byte) {
            uri.push(byte as char);
        } else {
            uri.push_str(&format!("%{byte:02X}"));
        }
    }
    uri
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_uri_is_percent_encoded() {
        assert_eq!(
            file_uri(Path::new("/tmp/a b/ré/resources")),
            "file:///tmp/a%20b/r%C3%A9/resources"
        );
        assert_eq!(file_uri(Path::new("/x/100%")), "file:///x/100%25");
    }
}
