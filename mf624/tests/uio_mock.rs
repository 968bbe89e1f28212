//! The UIO bus on a mock sysfs tree and a plain file standing in for `/dev/uio0`: discovery,
//! identity checks, and the map K · page_size + offset arithmetic (little-endian registers).

use std::fs;
use std::path::{Path, PathBuf};

use mf624::bus::{Bar, BusError, RegisterBus};
use mf624::regs::{bar0, gpioc};
use mf624::uio::{UioBus, UioError, find_mf624, page_size, read_device_info};
use mf624::{CardOptions, IrcCountMode, IrcSetup, Mf624};

/// (offset, size) per map; offsets are deliberately not page-aligned, like the real BARs.
const MAPS: [(u64, u64); 3] = [(0x400, 0x1000), (0x9A0, 0x1000), (0xC80, 0x1000)];

struct Mock {
    _dir: tempfile::TempDir,
    sysfs: PathBuf,
    dev: PathBuf,
}

fn write(path: &Path, text: &str) {
    fs::create_dir_all(path.parent().unwrap()).unwrap();
    fs::write(path, text).unwrap();
}

fn mock(name: &str, pci: Option<(&str, &str)>, maps: &[(u64, u64)]) -> Mock {
    let dir = tempfile::tempdir().unwrap();
    let sysfs = dir.path().join("class/uio/uio0");
    write(&sysfs.join("name"), &format!("{name}\n"));
    write(&sysfs.join("version"), "0.0.1\n");
    if let Some((vendor, device)) = pci {
        write(&sysfs.join("device/vendor"), &format!("{vendor}\n"));
        write(&sysfs.join("device/device"), &format!("{device}\n"));
    }
    for (k, &(offset, size)) in maps.iter().enumerate() {
        let m = sysfs.join(format!("maps/map{k}"));
        write(&m.join("name"), &format!("region{k}\n"));
        write(
            &m.join("addr"),
            &format!("0x{:x}\n", 0xfebf_0000u64 + k as u64 * 0x1000),
        );
        write(&m.join("size"), &format!("0x{size:x}\n"));
        write(&m.join("offset"), &format!("0x{offset:x}\n"));
    }
    let dev = dir.path().join("uio0");
    let len = maps
        .iter()
        .enumerate()
        .map(|(k, &(_, size))| k as u64 * page_size() + size)
        .max()
        .unwrap_or(0);
    fs::File::create(&dev).unwrap().set_len(len).unwrap();
    Mock {
        _dir: dir,
        sysfs,
        dev,
    }
}

fn healthy() -> Mock {
    mock("mf624", Some(("0x186c", "0x0624")), &MAPS)
}

/// Byte position of register `off` of map `k` in the device file.
fn file_pos(k: usize, off: u32) -> usize {
    (k as u64 * page_size() + MAPS[k].0 + u64::from(off)) as usize
}

#[test]
fn discovers_maps_from_sysfs() {
    let m = healthy();
    let info = read_device_info(&m.sysfs).unwrap();
    assert_eq!(info.name, "mf624");
    assert_eq!(info.pci_id, Some((0x186C, 0x0624)));
    assert_eq!(info.maps.len(), 3);
    assert_eq!(info.maps[1].addr, 0xfebf_1000);
    assert_eq!((info.maps[1].offset, info.maps[1].size), (0x9A0, 0x1000));
    assert_eq!(info.maps[1].window_len(), 0x1000 - 0x9A0);
    assert_eq!(info.maps[2].name, "region2");
}

#[test]
fn writes_land_at_page_times_index_plus_offset_little_endian() {
    let m = healthy();
    let mut bus = UioBus::open(&m.sysfs, &m.dev).unwrap();
    bus.write32(Bar::Bar4, 0x70, 0x1122_3344).unwrap();
    bus.write16(Bar::Bar2, 0x22, 0xBEEF).unwrap();
    bus.write32(Bar::Bar0, 0x54, 0x0640_06C0).unwrap();
    let bytes = fs::read(&m.dev).unwrap();
    assert_eq!(bytes[file_pos(2, 0x70)..][..4], [0x44, 0x33, 0x22, 0x11]);
    assert_eq!(bytes[file_pos(1, 0x22)..][..2], [0xEF, 0xBE]);
    assert_eq!(bytes[file_pos(0, 0x54)..][..4], [0xC0, 0x06, 0x40, 0x06]);
    // Nothing else was touched.
    assert_eq!(bytes.iter().filter(|&&b| b != 0).count(), 4 + 2 + 4);
}

#[test]
fn reads_see_the_file_bytes() {
    let m = healthy();
    let mut bytes = fs::read(&m.dev).unwrap();
    bytes[file_pos(2, 0x74)..][..4].copy_from_slice(&(-5i32).to_le_bytes());
    bytes[file_pos(1, 0x10)..][..2].copy_from_slice(&[0x5A, 0x00]);
    fs::write(&m.dev, &bytes).unwrap();
    let mut bus = UioBus::open(&m.sysfs, &m.dev).unwrap();
    assert_eq!(bus.read32(Bar::Bar4, 0x74).unwrap() as i32, -5);
    assert_eq!(bus.read16(Bar::Bar2, 0x10).unwrap(), 0x5A);
}

#[test]
fn accesses_are_bounded_by_the_window() {
    let m = healthy();
    let mut bus = UioBus::open(&m.sysfs, &m.dev).unwrap();
    let window = 0x1000 - 0x9A0;
    assert!(bus.write16(Bar::Bar2, window - 2, 1).is_ok());
    let e = bus.write16(Bar::Bar2, window, 1).unwrap_err();
    assert!(
        matches!(e, BusError::OutOfBounds { bar: Bar::Bar2, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("BAR2+0x660"), "{e}");
    assert!(matches!(
        bus.read32(Bar::Bar0, 0x4E),
        Err(BusError::Misaligned { .. })
    ));
}

#[test]
fn driver_init_over_the_mmapped_file() {
    let m = healthy();
    // IRCCTRL pre-filled with 0xFF, so only a real write of the configured word leaves the
    // value checked below.
    let mut bytes = fs::read(&m.dev).unwrap();
    bytes[file_pos(2, 0x6C)..][..4].fill(0xFF);
    fs::write(&m.dev, &bytes).unwrap();
    // One byte per channel (bits 8n+7..8n): MODE [1:0], BLOCK [3:2] = 00 counting, RESET [6:4]
    // = 000, FILTER [7]. Channel 0 quadrature; 1 rising edges + filter = 0x81; 2 falling edges
    // = 0x02; 3 both edges = 0x03.
    let irc = [
        IrcSetup::default(),
        IrcSetup {
            mode: IrcCountMode::RisingEdges,
            filter: true,
        },
        IrcSetup {
            mode: IrcCountMode::FallingEdges,
            filter: false,
        },
        IrcSetup {
            mode: IrcCountMode::BothEdges,
            filter: false,
        },
    ];
    let options = CardOptions {
        irc,
        ..CardOptions::default()
    };
    let mut dev = Mf624::with_options(UioBus::open(&m.sysfs, &m.dev).unwrap(), options);
    dev.init().unwrap();
    let bytes = fs::read(&m.dev).unwrap();
    for ch in 0..8 {
        assert_eq!(
            bytes[file_pos(1, 0x20 + 2 * ch)..][..2],
            [0x00, 0x20],
            "DA{ch}"
        );
    }
    assert_eq!(
        bytes[file_pos(0, bar0::GPIOC)..][..4],
        (gpioc::BASE | gpioc::DACEN).to_le_bytes()
    );
    // The last IRCCTRL write (the configured modes, counting) is what the file holds.
    assert_eq!(bytes[file_pos(2, 0x6C)..][..4], [0x00, 0x81, 0x02, 0x03]);
    assert_eq!(dev.ircctrl_shadow(), 0x0302_8100);
    dev.safe_shutdown().unwrap();
    let bytes = fs::read(&m.dev).unwrap();
    assert_eq!(
        bytes[file_pos(0, bar0::GPIOC)..][..4],
        gpioc::BASE.to_le_bytes()
    );
}

#[test]
fn rejects_devices_that_are_not_an_mf624() {
    let m = mock("uio_pdrv_genirq", None, &MAPS);
    let e = UioBus::open(&m.sysfs, &m.dev).unwrap_err();
    assert!(matches!(e, UioError::NotMf624 { .. }), "{e}");
    assert!(e.to_string().contains("uio_pdrv_genirq"), "{e}");

    let m = mock("mf624", Some(("0x186c", "0x0634")), &MAPS);
    let e = UioBus::open(&m.sysfs, &m.dev).unwrap_err();
    assert!(e.to_string().contains("186c:0634"), "{e}");

    // Without PCI identity files the name alone is accepted.
    let m = mock("mf624", None, &MAPS);
    assert!(UioBus::open(&m.sysfs, &m.dev).is_ok());
}

#[test]
fn rejects_bad_maps_naming_them() {
    let m = mock("mf624", None, &MAPS[..2]);
    let e = UioBus::open(&m.sysfs, &m.dev).unwrap_err();
    assert!(matches!(e, UioError::MissingMap { index: 2, .. }), "{e}");

    let m = mock(
        "mf624",
        None,
        &[(0x0, 0x1000), (0x1000, 0x1000), (0, 0x1000)],
    );
    let e = UioBus::open(&m.sysfs, &m.dev).unwrap_err();
    assert!(e.to_string().starts_with("map1 (BAR2)"), "{e}");

    let m = mock("mf624", None, &[(0x0, 0x1000), (0x0, 0x1000), (0x0, 0x40)]);
    let e = UioBus::open(&m.sysfs, &m.dev).unwrap_err();
    assert!(
        e.to_string().contains("map2 (BAR4)") && e.to_string().contains("0x80"),
        "{e}"
    );

    let m = healthy();
    fs::write(m.sysfs.join("maps/map0/offset"), "zz\n").unwrap();
    let e = UioBus::open(&m.sysfs, &m.dev).unwrap_err();
    assert!(
        matches!(e, UioError::Parse { .. }) && e.to_string().contains("map0/offset"),
        "{e}"
    );

    let m = healthy();
    let e = UioBus::open(&m.sysfs, &m.dev.with_extension("missing")).unwrap_err();
    assert!(matches!(e, UioError::Io { .. }), "{e}");

    // A device file shorter than the maps sysfs describes is refused before mapping: touching
    // a mapping past a file's end raises SIGBUS, which would kill the test process here.
    let m = healthy();
    let short = 2 * page_size() + MAPS[2].1 - 1;
    fs::OpenOptions::new()
        .write(true)
        .open(&m.dev)
        .unwrap()
        .set_len(short)
        .unwrap();
    let e = UioBus::open(&m.sysfs, &m.dev).unwrap_err();
    assert!(
        matches!(e, UioError::BadMap { index: 2, .. })
            && e.to_string()
                .contains(&format!("is a {short}-byte file, shorter than")),
        "{e}"
    );
}

#[test]
fn finds_mf624_among_uio_devices() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    write(&root.join("uio0/name"), "uio_pdrv\n");
    write(&root.join("uio10/name"), "mf624\n");
    write(&root.join("uio3/name"), "mf624\n");
    write(&root.join("unrelated/name"), "mf624\n");
    assert_eq!(find_mf624(root).unwrap(), ["uio3", "uio10"]);
    assert!(matches!(
        find_mf624(&root.join("uio0")),
        Err(UioError::NotFound(_))
    ));
}
