//! The glibc baseline of an FMU binary: every dynamic symbol it binds to a versioned glibc
//! symbol (`memcpy@GLIBC_2.14`), read from its ELF symbol-version tables. A binary that needs a
//! version newer than [`BASELINE`] does not load on the systems the FMUs promise to run on
//! (RHEL/CentOS 7, Ubuntu 18.04, most lab PCs), so packing refuses it.

use anyhow::{Context, Result, bail};
use goblin::elf::Elf;

/// The oldest glibc the packed binaries support: manylinux2014's, RHEL/CentOS 7's.
pub const BASELINE: (u32, u32) = (2, 17);

/// One dynamic symbol bound to a symbol version (`GLIBC_2.14`) of a needed library.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Versioned {
    pub symbol: String,
    pub version: String,
}

impl std::fmt::Display for Versioned {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}@{}", self.symbol, self.version)
    }
}

/// `GLIBC_2.14` → (2, 14); `None` for other version names (`GCC_3.0`, `GLIBC_PRIVATE`).
pub fn glibc_version(name: &str) -> Option<(u32, u32)> {
    let rest = name.strip_prefix("GLIBC_")?;
    let mut parts = rest.split('.');
    let major = parts.next()?.parse().ok()?;
    let minor = parts.next().map_or(Some(0), |m| m.parse().ok())?;
    Some((major, minor))
}

/// Every dynamic symbol of the ELF image `bytes` that needs a version of another library.
pub fn versioned_symbols(bytes: &[u8]) -> Result<Vec<Versioned>> {
    let elf = Elf::parse(bytes).context("not an ELF file")?;
    // Version index → name, from the version-needs section (.gnu.version_r).
    let mut names = std::collections::HashMap::new();
    if let Some(verneed) = &elf.verneed {
        for need in verneed.iter() {
            for aux in need.iter() {
                let name = elf
                    .dynstrtab
                    .get_at(aux.vna_name)
                    .context("a version name lies outside the string table")?;
                names.insert(aux.vna_other, name.to_string());
            }
        }
    }
    let Some(versym) = &elf.versym else {
        return Ok(Vec::new());
    };
    let mut found = Vec::new();
    for (i, sym) in elf.dynsyms.iter().enumerate() {
        let Some(v) = versym.get_at(i) else { continue };
        // Only undefined symbols are bound to another library's version.
        if sym.st_shndx != 0 {
            continue;
        }
        if let Some(version) = names.get(&v.version()) {
            let symbol = elf.dynstrtab.get_at(sym.st_name).unwrap_or("?").to_string();
            found.push(Versioned {
                symbol,
                version: version.clone(),
            });
        }
    }
    Ok(found)
}

/// The symbols of `bytes` that need a glibc newer than [`BASELINE`].
pub fn newer_than_baseline(bytes: &[u8]) -> Result<Vec<Versioned>> {
    Ok(versioned_symbols(bytes)?
        .into_iter()
        .filter(|s| glibc_version(&s.version).is_some_and(|v| v > BASELINE))
        .collect())
}

/// Refuses a binary that needs a glibc newer than the baseline, naming every such symbol.
pub fn check(what: &str, bytes: &[u8]) -> Result<()> {
    let newer = newer_than_baseline(bytes).with_context(|| what.to_string())?;
    if !newer.is_empty() {
        let list: Vec<String> = newer.iter().map(ToString::to_string).collect();
        bail!(
            "{what} needs a glibc newer than {}.{} ({}): it would not load on the systems the \
             FMUs support; build it with `cargo zigbuild --target x86_64-unknown-linux-gnu.2.17`",
            BASELINE.0,
            BASELINE.1,
            list.join(", ")
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;
    use std::path::Path;

    #[test]
    fn version_names_compare_as_numbers() {
        assert_eq!(glibc_version("GLIBC_2.2.5"), Some((2, 2)));
        assert_eq!(glibc_version("GLIBC_2.17"), Some((2, 17)));
        assert_eq!(glibc_version("GLIBC_2.34"), Some((2, 34)));
        assert_eq!(glibc_version("GCC_3.0"), None);
        assert_eq!(glibc_version("GLIBC_PRIVATE"), None);
        assert!(glibc_version("GLIBC_2.9").unwrap() < glibc_version("GLIBC_2.14").unwrap());
    }

    /// This test program, built for the host (Debian 12, glibc 2.36), binds symbols of glibc
    /// 2.34 (libpthread merged into libc): the check must see them, as `objdump -T` does.
    #[test]
    fn a_host_built_binary_is_caught_and_agrees_with_objdump() {
        let exe = std::env::current_exe().unwrap();
        let bytes = std::fs::read(&exe).unwrap();
        let all = versioned_symbols(&bytes).unwrap();
        assert!(
            all.iter()
                .any(|s| s.symbol == "malloc" && s.version == "GLIBC_2.2.5"),
            "{all:?}"
        );
        let newer = newer_than_baseline(&bytes).unwrap();
        assert!(
            !newer.is_empty(),
            "a host binary with only glibc <= 2.17 symbols?"
        );
        assert!(
            check("this test", &bytes)
                .unwrap_err()
                .to_string()
                .contains("GLIBC_2.")
        );
        if let Ok(out) = std::process::Command::new("objdump")
            .arg("-T")
            .arg(&exe)
            .output()
        {
            let text = String::from_utf8_lossy(&out.stdout);
            for s in &all {
                assert!(
                    text.lines().any(|l| l.contains(&format!("({})", s.version))
                        && l.split_whitespace().last() == Some(s.symbol.as_str())),
                    "objdump -T does not list {s}"
                );
            }
        }
    }

    /// The packed FMUs: every versioned symbol of every binary is at most GLIBC_2.17.
    #[test]
    #[ignore = "needs dist/*.fmu and dist/fmi3/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
    fn the_packed_binaries_load_on_glibc_2_17() {
        let dist = Path::new(env!("CARGO_MANIFEST_DIR")).join("../dist");
        let mut binaries = 0;
        // FMI 2.0 archives in dist/, FMI 3.0 ones in dist/fmi3/, each with its platform folder.
        for (dir, platform) in [("", "linux64"), ("fmi3/", "x86_64-linux")] {
            for fmu in ["CE150Plant.fmu", "DOBController.fmu"] {
                let fmu = format!("{dir}{fmu}");
                let file = std::fs::File::open(dist.join(&fmu)).unwrap();
                let mut zip = zip::ZipArchive::new(file).unwrap();
                let names: Vec<String> = zip.file_names().map(|n| n.unwrap().to_string()).collect();
                let platforms: Vec<&String> = names
                    .iter()
                    .filter(|n| n.starts_with("binaries/"))
                    .collect();
                assert!(
                    platforms
                        .iter()
                        .all(|n| n.starts_with(&format!("binaries/{platform}/"))),
                    "{fmu}: {platforms:?}"
                );
                for name in names.iter().filter(|n| n.ends_with(".so")) {
                    let mut bytes = Vec::new();
                    zip.by_name(name).unwrap().read_to_end(&mut bytes).unwrap();
                    let all = versioned_symbols(&bytes).unwrap();
                    assert!(all.len() > 10, "{fmu} {name}: only {all:?}");
                    let newer = newer_than_baseline(&bytes).unwrap();
                    assert!(newer.is_empty(), "{fmu} {name} needs {newer:?}");
                    binaries += 1;
                }
            }
        }
        assert_eq!(binaries, 4);
    }
}
