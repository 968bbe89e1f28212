//! Files the master reads whole (experiment files, specs, input and data tables), bounded:
//! a FIFO, a device, a directory or a file past the limit is refused, naming both, before it
//! can fill memory (`/dev/zero` given as an input file would otherwise be read forever).
//!
//! The errors are [`io::Error`]s whose text says what was wrong; callers add the path.

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

/// The most a settings file (an experiment, a sweep spec, a parameter set, a wiring) may
/// hold: far beyond any written by hand or by a tool.
pub const SETTINGS_LIMIT: u64 = 16 << 20;

/// The most a data file (an input table, a logged run) may hold.
pub const DATA_LIMIT: u64 = 1 << 30;

fn refuse(what: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, what)
}

/// A size in the units people read.
pub fn human_bytes(n: u64) -> String {
    match n {
        n if n >= 1 << 30 => format!("{:.1} GiB", n as f64 / (1u64 << 30) as f64),
        n if n >= 1 << 20 => format!("{:.1} MiB", n as f64 / (1u64 << 20) as f64),
        n if n >= 1 << 10 => format!("{:.1} KiB", n as f64 / 1024.0),
        n => format!("{n} bytes"),
    }
}

/// Refuses what is not a regular file of at most `limit` bytes.
fn check(meta: &std::fs::Metadata, limit: u64) -> io::Result<()> {
    if !meta.is_file() {
        let kind = if meta.is_dir() {
            "a directory"
        } else {
            "not a regular file (a pipe, a socket or a device)"
        };
        return Err(refuse(format!("{kind}: only a regular file is read")));
    }
    if meta.len() > limit {
        return Err(refuse(format!(
            "{} is more than the {} this reader takes",
            human_bytes(meta.len()),
            human_bytes(limit)
        )));
    }
    Ok(())
}

/// Opens `path` for reading at most `limit` bytes: it must be a regular file no larger than
/// that (checked before opening, as opening a FIFO waits for a writer, and again on the
/// opened file), and the reader stops one byte past the limit should the file grow.
pub fn open_limited(path: &Path, limit: u64) -> io::Result<io::Take<File>> {
    check(&std::fs::metadata(path)?, limit)?;
    let file = File::open(path)?;
    check(&file.metadata()?, limit)?;
    Ok(file.take(limit + 1))
}

/// The whole of `path`, at most `limit` bytes (see [`open_limited`]).
pub fn read_limited(path: &Path, limit: u64) -> io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    open_limited(path, limit)?.read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(refuse(format!(
            "it grew past the {} this reader takes while it was read",
            human_bytes(limit)
        )));
    }
    Ok(bytes)
}

/// The whole of `path` as UTF-8 text, at most `limit` bytes.
pub fn read_text(path: &Path, limit: u64) -> io::Result<String> {
    String::from_utf8(read_limited(path, limit)?)
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, format!("not UTF-8 text: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_device_a_fifo_and_a_directory_are_refused_without_reading() {
        // /dev/zero never ends: read whole it would fill memory.
        let e = read_limited(Path::new("/dev/zero"), SETTINGS_LIMIT).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let e = read_text(dir.path(), SETTINGS_LIMIT).unwrap_err();
        assert!(e.to_string().contains("a directory"), "{e}");
        let fifo = dir.path().join("fifo");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: a NUL-terminated path and a plain mode.
        assert_eq!(unsafe { libc_mkfifo(c.as_ptr(), 0o600) }, 0);
        // No writer ever comes: opening it would wait forever, so it is refused unopened.
        let e = read_limited(&fifo, SETTINGS_LIMIT).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
    }

    unsafe extern "C" {
        #[link_name = "mkfifo"]
        fn libc_mkfifo(path: *const std::ffi::c_char, mode: u32) -> i32;
    }

    #[test]
    fn a_file_past_the_limit_is_refused_naming_both_sizes() {
        let f = tempfile::NamedTempFile::new().unwrap();
        std::fs::write(f.path(), vec![b'a'; 3000]).unwrap();
        let e = read_limited(f.path(), 2048).unwrap_err();
        assert_eq!(
            e.to_string(),
            "2.9 KiB is more than the 2.0 KiB this reader takes"
        );
        assert_eq!(read_limited(f.path(), 3000).unwrap().len(), 3000);
        std::fs::write(f.path(), [0xff, 0xfe]).unwrap();
        assert!(
            read_text(f.path(), 10)
                .unwrap_err()
                .to_string()
                .contains("UTF-8")
        );
    }
}
