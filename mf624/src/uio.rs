//! The real bus: the card's BARs mmapped from `/dev/uioN` of the `uio_mf624` kernel driver.
//!
//! The MF624's BARs are not page-aligned. `uio_mf624` reports each map as a page-aligned
//! `addr`, a page-rounded `size` and the BAR's `offset` inside the first page; map K is mmapped
//! at file offset K·page_size and the registers start at `ptr + offset`
//! (Linux `Documentation/driver-api/uio-howto.rst`, `drivers/uio/uio_mf624.c`).
//! The sysfs directory and the device node are parameters, so discovery and the offset
//! arithmetic can be exercised on a mock directory tree and a plain file.

use std::fs::{File, OpenOptions};
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};

use crate::bus::{Bar, BusError, RegisterBus, check_access};

/// PCI vendor ID of Humusoft.
pub const MF624_VENDOR_ID: u16 = 0x186C;
/// PCI device ID of the MF624.
pub const MF624_DEVICE_ID: u16 = 0x0624;
/// The `name` that `uio_mf624` registers.
pub const MF624_UIO_NAME: &str = "mf624";
/// Smallest window per BAR that holds the registers the driver uses
/// (GPIOC at 0x54, DA7 at 0x2E, IRC3 at 0x7C).
pub const MIN_WINDOW: [u64; 3] = [0x58, 0x30, 0x80];

/// Why a UIO device could not be found, checked or mapped.
#[derive(Debug, thiserror::Error)]
pub enum UioError {
    #[error("cannot read {path}: {cause}")]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
    #[error("{path}: expected a hexadecimal number, found {text:?}")]
    Parse { path: PathBuf, text: String },
    #[error("{path}: not an MF624 ({found})")]
    NotMf624 { path: PathBuf, found: String },
    #[error("{path}: map{index} is missing (the MF624 needs map0, map1 and map2)")]
    MissingMap { path: PathBuf, index: usize },
    #[error("map{index} ({bar}): {reason}")]
    BadMap {
        index: usize,
        bar: Bar,
        reason: String,
    },
    #[error("cannot mmap map{index} ({bar}) of {path}: {cause}")]
    Mmap {
        path: PathBuf,
        index: usize,
        bar: Bar,
        cause: std::io::Error,
    },
    #[error("no UIO device named \"mf624\" under {0}")]
    NotFound(PathBuf),
}

/// One memory map as sysfs describes it (`maps/mapK/{name,addr,size,offset}`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UioMapInfo {
    pub index: usize,
    pub name: String,
    /// Page-aligned physical start.
    pub addr: u64,
    /// Bytes to mmap (page-rounded on current kernels).
    pub size: u64,
    /// Where the BAR starts inside the mapping.
    pub offset: u64,
}

impl UioMapInfo {
    /// Bytes of registers reachable from `ptr + offset`.
    pub fn window_len(&self) -> u64 {
        self.size.saturating_sub(self.offset)
    }
}

/// What sysfs says about one `uioN` device.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UioDeviceInfo {
    pub sysfs_dir: PathBuf,
    pub name: String,
    /// PCI vendor and device ID, when `device/vendor` and `device/device` exist.
    pub pci_id: Option<(u16, u16)>,
    pub maps: Vec<UioMapInfo>,
}

/// Parses sysfs hex such as `0x186c\n` or `0xfebf1000`.
pub fn parse_hex(text: &str) -> Option<u64> {
    let t = text.trim();
    let digits = t
        .strip_prefix("0x")
        .or_else(|| t.strip_prefix("0X"))
        .unwrap_or(t);
    if digits.is_empty() {
        return None;
    }
    u64::from_str_radix(digits, 16).ok()
}

fn read_text(path: &Path) -> Result<String, UioError> {
    std::fs::read_to_string(path).map_err(|cause| UioError::Io {
        path: path.to_owned(),
        cause,
    })
}

fn read_hex(path: &Path) -> Result<u64, UioError> {
    let text = read_text(path)?;
    parse_hex(&text).ok_or_else(|| UioError::Parse {
        path: path.to_owned(),
        text: text.trim().to_owned(),
    })
}

/// Reads `name`, the PCI ID and the maps of the UIO device at `sysfs_dir`
/// (e.g. `/sys/class/uio/uio0`). Does not check that it is an MF624.
pub fn read_device_info(sysfs_dir: &Path) -> Result<UioDeviceInfo, UioError> {
    let name = read_text(&sysfs_dir.join("name"))?.trim().to_owned();
    let vendor_path = sysfs_dir.join("device/vendor");
    let device_path = sysfs_dir.join("device/device");
    let pci_id = if vendor_path.exists() && device_path.exists() {
        let vendor = read_hex(&vendor_path)?;
        let device = read_hex(&device_path)?;
        let narrow = |v: u64, p: &Path| {
            u16::try_from(v).map_err(|_| UioError::Parse {
                path: p.to_owned(),
                text: format!("{v:#x}"),
            })
        };
        Some((narrow(vendor, &vendor_path)?, narrow(device, &device_path)?))
    } else {
        None
    };
    let mut maps = Vec::new();
    loop {
        let dir = sysfs_dir.join(format!("maps/map{}", maps.len()));
        if !dir.is_dir() {
            break;
        }
        let map_name = read_text(&dir.join("name"))
            .map(|s| s.trim().to_owned())
            .unwrap_or_default();
        maps.push(UioMapInfo {
            index: maps.len(),
            name: map_name,
            addr: read_hex(&dir.join("addr"))?,
            size: read_hex(&dir.join("size"))?,
            offset: read_hex(&dir.join("offset"))?,
        });
    }
    Ok(UioDeviceInfo {
        sysfs_dir: sysfs_dir.to_owned(),
        name,
        pci_id,
        maps,
    })
}

/// Checks that `info` describes an MF624 with the three maps the driver needs.
pub fn check_mf624(info: &UioDeviceInfo) -> Result<(), UioError> {
    if info.name != MF624_UIO_NAME {
        return Err(UioError::NotMf624 {
            path: info.sysfs_dir.join("name"),
            found: format!("name is {:?}, expected \"mf624\"", info.name),
        });
    }
    if let Some((vendor, device)) = info.pci_id
        && (vendor, device) != (MF624_VENDOR_ID, MF624_DEVICE_ID)
    {
        return Err(UioError::NotMf624 {
            path: info.sysfs_dir.join("device"),
            found: format!("PCI ID {vendor:04x}:{device:04x}, expected 186c:0624"),
        });
    }
    for bar in Bar::ALL {
        let index = bar.uio_map_index();
        let Some(map) = info.maps.get(index) else {
            return Err(UioError::MissingMap {
                path: info.sysfs_dir.join("maps"),
                index,
            });
        };
        if map.offset >= map.size {
            return Err(UioError::BadMap {
                index,
                bar,
                reason: format!(
                    "offset {:#x} is not inside the {:#x}-byte map",
                    map.offset, map.size
                ),
            });
        }
        if !map.offset.is_multiple_of(4) {
            return Err(UioError::BadMap {
                index,
                bar,
                reason: format!("offset {:#x} is not 32-bit aligned", map.offset),
            });
        }
        if map.window_len() < MIN_WINDOW[index] {
            return Err(UioError::BadMap {
                index,
                bar,
                reason: format!(
                    "window of {:#x} bytes is smaller than the {:#x} bytes the registers need",
                    map.window_len(),
                    MIN_WINDOW[index]
                ),
            });
        }
    }
    Ok(())
}

/// Scans `class_root` (normally `/sys/class/uio`) for devices named "mf624" and returns the
/// matching `uioN` names in ascending order.
pub fn find_mf624(class_root: &Path) -> Result<Vec<String>, UioError> {
    let entries = std::fs::read_dir(class_root).map_err(|cause| UioError::Io {
        path: class_root.to_owned(),
        cause,
    })?;
    let mut found: Vec<(u32, String)> = entries
        .filter_map(Result::ok)
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let n: u32 = name.strip_prefix("uio")?.parse().ok()?;
            let dev = std::fs::read_to_string(e.path().join("name")).ok()?;
            (dev.trim() == MF624_UIO_NAME).then_some((n, name))
        })
        .collect();
    if found.is_empty() {
        return Err(UioError::NotFound(class_root.to_owned()));
    }
    found.sort();
    Ok(found.into_iter().map(|(_, n)| n).collect())
}

/// The system page size, which is the unit of UIO map offsets.
pub fn page_size() -> u64 {
    // SAFETY: sysconf has no preconditions; it only reads a system constant.
    let size = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    if size > 0 { size as u64 } else { 4096 }
}

/// One mmapped BAR.
#[derive(Debug)]
struct Window {
    /// Start of the mapping (page-aligned), as returned by mmap.
    map_ptr: *mut libc::c_void,
    map_len: usize,
    /// Start of the registers: `map_ptr + offset`.
    regs: *mut u8,
    /// Bytes of registers from `regs`.
    len: u64,
}

impl Drop for Window {
    fn drop(&mut self) {
        // SAFETY: map_ptr/map_len are exactly what mmap returned, and the mapping is unmapped
        // only here, once.
        unsafe {
            libc::munmap(self.map_ptr, self.map_len);
        }
    }
}

/// Register access to a real MF624 through its UIO device node.
#[derive(Debug)]
pub struct UioBus {
    windows: [Window; 3],
    info: UioDeviceInfo,
    _file: File,
}

// SAFETY: the mappings are owned exclusively by this value and every access goes through
// `&mut self`, so moving the bus to another thread cannot create concurrent access.
unsafe impl Send for UioBus {}

impl UioBus {
    /// Opens `/sys/class/uio/uio{n}` and `/dev/uio{n}`.
    pub fn open_index(n: u32) -> Result<Self, UioError> {
        Self::open(
            Path::new(&format!("/sys/class/uio/uio{n}")),
            Path::new(&format!("/dev/uio{n}")),
        )
    }

    /// Opens the lowest-numbered UIO device named "mf624".
    pub fn open_first() -> Result<Self, UioError> {
        let root = Path::new("/sys/class/uio");
        let names = find_mf624(root)?;
        let name = names
            .first()
            .ok_or_else(|| UioError::NotFound(root.to_owned()))?;
        Self::open(&root.join(name), &Path::new("/dev").join(name))
    }

    /// Checks the device described at `sysfs_dir` is an MF624 and maps its three BARs from
    /// `device_path`.
    pub fn open(sysfs_dir: &Path, device_path: &Path) -> Result<Self, UioError> {
        let info = read_device_info(sysfs_dir)?;
        check_mf624(&info)?;
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .open(device_path)
            .map_err(|cause| UioError::Io {
                path: device_path.to_owned(),
                cause,
            })?;
        let page = page_size();
        // A regular file standing in for the device (a wrong path, a test image) must hold every
        // map it is asked for: a mapping past its end would fault (SIGBUS) on the first access.
        // A character device's regions are checked by the kernel's mmap instead.
        let meta = file.metadata().map_err(|cause| UioError::Io {
            path: device_path.to_owned(),
            cause,
        })?;
        if meta.is_file() {
            for bar in Bar::ALL {
                let index = bar.uio_map_index();
                let needed = index as u64 * page + info.maps[index].size;
                if meta.len() < needed {
                    return Err(UioError::BadMap {
                        index,
                        bar,
                        reason: format!(
                            "{} is a {}-byte file, shorter than the {needed} bytes map{index} \
                             needs (a UIO device node is a character device)",
                            device_path.display(),
                            meta.len()
                        ),
                    });
                }
            }
        }
        let map = |bar: Bar| -> Result<Window, UioError> {
            let index = bar.uio_map_index();
            let m = &info.maps[index];
            let bad = |reason: String| UioError::BadMap { index, bar, reason };
            let map_len = usize::try_from(m.size)
                .map_err(|_| bad(format!("size {:#x} too large", m.size)))?;
            let file_off = libc::off_t::try_from(index as u64 * page)
                .map_err(|_| bad("file offset overflows off_t".into()))?;
            // SAFETY: a fresh shared mapping of an open descriptor at a kernel-chosen address;
            // no existing memory is affected, and the result is checked against MAP_FAILED.
            let ptr = unsafe {
                libc::mmap(
                    std::ptr::null_mut(),
                    map_len,
                    libc::PROT_READ | libc::PROT_WRITE,
                    libc::MAP_SHARED,
                    file.as_raw_fd(),
                    file_off,
                )
            };
            if ptr == libc::MAP_FAILED {
                return Err(UioError::Mmap {
                    path: device_path.to_owned(),
                    index,
                    bar,
                    cause: std::io::Error::last_os_error(),
                });
            }
            // SAFETY: offset < size (checked by check_mf624), so the result stays inside
            // the mapping.
            let regs = unsafe { ptr.cast::<u8>().add(m.offset as usize) };
            Ok(Window {
                map_ptr: ptr,
                map_len,
                regs,
                len: m.window_len(),
            })
        };
        let windows = [map(Bar::Bar0)?, map(Bar::Bar2)?, map(Bar::Bar4)?];
        Ok(UioBus {
            windows,
            info,
            _file: file,
        })
    }

    /// The sysfs description the bus was opened with.
    pub fn info(&self) -> &UioDeviceInfo {
        &self.info
    }

    /// Pointer to a checked register.
    fn reg(&self, bar: Bar, off: u32, width_bits: u32) -> Result<*mut u8, BusError> {
        let w = &self.windows[bar.uio_map_index()];
        check_access(bar, off, width_bits, w.len)?;
        // SAFETY: check_access proved off + width <= len, and len bytes follow `regs` inside
        // the mapping.
        let p = unsafe { w.regs.add(off as usize) };
        if !(p as usize).is_multiple_of(width_bits as usize / 8) {
            return Err(BusError::Misaligned {
                bar,
                off,
                width: width_bits,
            });
        }
        Ok(p)
    }
}

impl RegisterBus for UioBus {
    fn read16(&mut self, bar: Bar, off: u32) -> Result<u16, BusError> {
        let p = self.reg(bar, off, 16)?;
        // SAFETY: `reg` checked bounds and 2-byte alignment inside a live mapping.
        Ok(u16::from_le(unsafe { p.cast::<u16>().read_volatile() }))
    }

    fn write16(&mut self, bar: Bar, off: u32, value: u16) -> Result<(), BusError> {
        let p = self.reg(bar, off, 16)?;
        // SAFETY: `reg` checked bounds and 2-byte alignment inside a live writable mapping.
        unsafe { p.cast::<u16>().write_volatile(value.to_le()) };
        Ok(())
    }

    fn read32(&mut self, bar: Bar, off: u32) -> Result<u32, BusError> {
        let p = self.reg(bar, off, 32)?;
        // SAFETY: `reg` checked bounds and 4-byte alignment inside a live mapping.
        Ok(u32::from_le(unsafe { p.cast::<u32>().read_volatile() }))
    }

    fn write32(&mut self, bar: Bar, off: u32, value: u32) -> Result<(), BusError> {
        let p = self.reg(bar, off, 32)?;
        // SAFETY: `reg` checked bounds and 4-byte alignment inside a live writable mapping.
        unsafe { p.cast::<u32>().write_volatile(value.to_le()) };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_sysfs_hex() {
        assert_eq!(parse_hex("0x186c\n"), Some(0x186C));
        assert_eq!(parse_hex("0xfebf1000"), Some(0xFEBF_1000));
        assert_eq!(parse_hex("0x0"), Some(0));
        assert_eq!(parse_hex("624"), Some(0x624));
        assert_eq!(parse_hex("0x"), None);
        assert_eq!(parse_hex("zz"), None);
        assert_eq!(parse_hex(""), None);
    }
}
