//! `cargo xtask fmus`: build the FMU libraries in release mode and pack `dist/*.fmu` (FMI 2.0)
//! and `dist/fmi3/*.fmu` (FMI 3.0). Each version's archive gets a library of its own, built from
//! the same crate with and without its `fmi3` feature: the FMI 2.0 archives stay exactly what
//! they were, and neither library exports the other version's functions.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use super::TOOLS_BIN;
use crate::catalog::{FMUS, FmuSpec};
use crate::symbols::Version;
use crate::{glibc, model_identifier, pack, process, symbols};

/// The platform of the packed binaries: x86-64 Linux, linked against glibc 2.17's symbols so
/// that they load on RHEL/CentOS 7, Ubuntu 18.04 and later (the host build, for the tests,
/// stays as it is).
pub const FMU_TARGET: &str = "x86_64-unknown-linux-gnu";
const GLIBC_TARGET: &str = "x86_64-unknown-linux-gnu.2.17";

/// Builds and packs every FMU of the catalog, FMI 2.0 then FMI 3.0; returns the archives
/// written.
pub fn run(root: &Path) -> Result<Vec<PathBuf>> {
    let tools = root.join(TOOLS_BIN);
    if !tools.join("cargo-zigbuild").is_file() {
        anyhow::bail!(
            "{} has no cargo-zigbuild: run scripts/bootstrap.sh (it installs the glibc 2.17 \
             toolchain from scripts/build-tools.txt)",
            tools.display()
        );
    }
    let release = target_dir(root).join(FMU_TARGET).join("release");
    let mut written = Vec::new();
    for version in [Version::Fmi2, Version::Fmi3] {
        // The second build replaces the libraries of the first in the target directory, so
        // each version is packed before the next is built.
        build(root, &tools, version)?;
        for spec in FMUS {
            written.push(pack_one(root, &release, &spec, version, None)?);
            if let (Version::Fmi3, Some(period)) = (version, spec.sample_period) {
                written.push(pack_one(root, &release, &spec, version, Some(period))?);
            }
        }
    }
    Ok(written)
}

/// `cargo zigbuild --release` of every FMU crate, with the `fmi3` feature for FMI 3.0.
fn build(root: &Path, tools: &Path, version: Version) -> Result<()> {
    let mut build = process::cargo(root);
    // cargo finds `cargo zigbuild` on PATH, and cargo-zigbuild finds zig through the same
    // environment's `python3 -m ziglang`.
    let path = std::env::var_os("PATH").unwrap_or_default();
    let mut dirs = vec![tools.to_path_buf()];
    dirs.extend(std::env::split_paths(&path));
    build.env("PATH", std::env::join_paths(dirs)?);
    build.args(["zigbuild", "--release", "--target", GLIBC_TARGET]);
    // Whole-program optimisation for the shipped binaries only (the host builds keep their
    // profile): the export layer's checks inline into each model's entry points, which takes
    // a few per cent off every FMI call, for some seconds of build.
    build.env("CARGO_PROFILE_RELEASE_LTO", "fat");
    build.env("CARGO_PROFILE_RELEASE_CODEGEN_UNITS", "1");
    for spec in FMUS {
        build.args(["-p", spec.crate_name]);
    }
    if version == Version::Fmi3 {
        let features: Vec<String> = FMUS
            .iter()
            .map(|spec| format!("{}/fmi3", spec.crate_name))
            .collect();
        build.args(["--features", &features.join(",")]);
    }
    process::run(&mut build)
}

/// The FMU's `index.html` with its `<!-- VARIABLES -->` placeholder replaced by the table of the
/// model description and its `<!-- LOGGING -->` placeholder by the log categories and how they
/// are switched (from the description `xml` and the export layer's policy), written below the
/// target directory.
fn documentation_page(
    root: &Path,
    spec: &FmuSpec,
    md: &fmu_build::Description,
    xml: &str,
    version: Version,
    archive: &str,
) -> Result<PathBuf> {
    let source = root.join(spec.doc_dir).join("index.html");
    let html =
        fs::read_to_string(&source).with_context(|| format!("reading {}", source.display()))?;
    if !html.contains(crate::logging_doc::PLACEHOLDER) {
        anyhow::bail!(
            "{} has no {} placeholder for its logging section",
            source.display(),
            crate::logging_doc::PLACEHOLDER
        );
    }
    let logging =
        crate::logging_doc::logging_html(xml).map_err(|e| anyhow::anyhow!("{}: {e}", spec.xml))?;
    let mut page = html
        .replace("<!-- VARIABLES -->", &fmu_build::variables_html(md))
        .replace(crate::logging_doc::PLACEHOLDER, &logging);
    if version == Version::Fmi3 {
        page = with_fmi3_note(&page)?;
    }
    let out_dir = doc_out_dir(root, archive, version);
    fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let out = out_dir.join("index.html");
    fs::write(&out, page).with_context(|| format!("writing {}", out.display()))?;
    Ok(out)
}

/// The model description as packed: the source XML with `generationDateAndTime` set to the
/// commit time of the sources (so packing the same commit twice gives the same archive), or
/// as it is outside a git checkout. Written below the target directory.
fn stamped_description(
    root: &Path,
    spec: &FmuSpec,
    text: &str,
    version: Version,
    archive: &str,
) -> Result<PathBuf> {
    let stamped = match commit_time(root) {
        Some(t) => stamp(text, &t).with_context(|| spec.xml.to_string())?,
        None => {
            println!(
                "note: not a git checkout: {} has no generationDateAndTime",
                spec.name
            );
            text.to_string()
        }
    };
    let out_dir = doc_out_dir(root, archive, version);
    fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let out = out_dir.join("modelDescription.xml");
    fs::write(&out, stamped).with_context(|| format!("writing {}", out.display()))?;
    Ok(out)
}

/// The page is written once, for the FMI 2.0 archive (whose files stay as they were); the FMI
/// 3.0 archive's copy says, after its heading, how to read it for FMI 3.0.
const FMI3_NOTE: &str = "<p><strong>FMI 3.0 archive.</strong> This is the FMI 3.0 build of the \
same model (<code>binaries/x86_64-linux</code>, the FMI 3.0 functions only). The page is written \
for FMI 2.0: read each <code>fmi2…</code> function and status as its <code>fmi3…</code> \
counterpart (<code>fmi2Error</code> as <code>fmi3Error</code>, <code>fmi2DoStep</code> as \
<code>fmi3DoStep</code>), Real as Float64, Integer as Int32 (an Enumeration is read with \
<code>fmi3GetInt64</code>). FMI 3.0 value references are unique across types: a Real keeps its \
number, an Integer or Enumeration is 10000 + its number, a Boolean 20000 + its number; \
<code>time</code> is 40000 and event indicator k is 40000 + k, as modelDescription.xml \
lists them.</p>";

fn with_fmi3_note(page: &str) -> Result<String> {
    let at = page
        .find("</h1>")
        .ok_or_else(|| anyhow::anyhow!("the documentation page has no <h1> heading"))?
        + "</h1>".len();
    Ok(format!("{}\n{FMI3_NOTE}{}", &page[..at], &page[at..]))
}

/// Where the packed files of one FMU and version are written (below the target directory).
fn doc_out_dir(root: &Path, archive: &str, version: Version) -> PathBuf {
    let base = target_dir(root).join("fmu-doc");
    match version {
        Version::Fmi2 => base.join(archive),
        Version::Fmi3 => base.join("fmi3").join(archive),
    }
}

/// The commit time of HEAD as an xs:dateTime in UTC, e.g. `2026-12-21T18:10:05Z`.
fn commit_time(root: &Path) -> Option<String> {
    let out = std::process::Command::new("git")
        .current_dir(root)
        .env("TZ", "UTC")
        .args([
            "log",
            "-1",
            "--format=%cd",
            "--date=format-local:%Y-%m-%dT%H:%M:%SZ",
        ])
        .output()
        .ok()?;
    let t = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (out.status.success() && !t.is_empty()).then_some(t)
}

/// `text` with `generationDateAndTime="{time}"` after its `generationTool` attribute.
fn stamp(text: &str, time: &str) -> Result<String> {
    if text.contains("generationDateAndTime=") {
        anyhow::bail!("generationDateAndTime is set at packing; the source must not give it");
    }
    let key = "generationTool=\"";
    let start = text
        .find(key)
        .ok_or_else(|| anyhow::anyhow!("the description has no generationTool attribute"))?;
    let end = start + key.len() + text[start + key.len()..].find('"').unwrap_or(0) + 1;
    Ok(format!(
        "{} generationDateAndTime=\"{time}\"{}",
        &text[..end],
        &text[end..]
    ))
}

/// Cargo's target directory, honouring `CARGO_TARGET_DIR` like cargo itself.
fn target_dir(root: &Path) -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) => root.join(dir),
        None => root.join("target"),
    }
}

/// Packs one archive: `version`'s, or with `scheduled` (FMI 3.0 only) the Scheduled Execution
/// one, whose sample clock's period is that parameter, as `dist/fmi3/<name>SE.fmu`.
fn pack_one(
    root: &Path,
    release: &Path,
    spec: &FmuSpec,
    version: Version,
    scheduled: Option<&str>,
) -> Result<PathBuf> {
    let xml = root.join(spec.xml);
    let source = fs::read_to_string(&xml).with_context(|| {
        format!(
            "{}: cannot read the model description {}",
            spec.name,
            xml.display()
        )
    })?;
    let (interfaces, md) = model_identifier::parse(&source, spec.xml)?;
    // FMI 3.0's description is written from the FMI 2.0 one, the one source of truth.
    let (text, platform, dist) = match version {
        Version::Fmi2 => (source, pack::FMI2_PLATFORM, root.join("dist")),
        Version::Fmi3 => (
            match scheduled {
                None => crate::fmi3_description::model_description(&source),
                Some(period) => crate::fmi3_description::scheduled_description(&source, period),
            }
            .map_err(|e| anyhow::anyhow!("{}: FMI 3.0 description: {e}", spec.xml))?,
            pack::FMI3_PLATFORM,
            root.join("dist").join("fmi3"),
        ),
    };
    let archive = match scheduled {
        None => spec.name.to_string(),
        Some(_) => format!("{}SE", spec.name),
    };
    let library = release.join(spec.lib_file);
    if !library.is_file() {
        anyhow::bail!(
            "{}: {} was not built by `cargo zigbuild --release -p {}` (is crate-type cdylib?)",
            spec.name,
            library.display(),
            spec.crate_name
        );
    }
    let bytes = fs::read(&library).with_context(|| format!("reading {}", library.display()))?;
    glibc::check(&format!("{}: {}", spec.name, library.display()), &bytes)?;
    if !symbols::check(&library, &interfaces, version).with_context(|| spec.name.to_string())? {
        println!(
            "note: `nm` not found, export check of {} skipped",
            spec.lib_file
        );
    }
    let mut contents = pack::layout(
        &xml,
        &library,
        &interfaces,
        &root.join(spec.doc_dir),
        platform,
    )
    .with_context(|| spec.name.to_string())?;
    contents.insert(
        "modelDescription.xml".into(),
        stamped_description(root, spec, &text, version, &archive)?,
    );
    let page = documentation_page(root, spec, &md, &text, version, &archive)?;
    contents.insert("documentation/index.html".into(), page);
    let out = dist.join(format!("{archive}.fmu"));
    pack::write_archive(&contents, &out)?;
    println!(
        "wrote {} ({} bytes):",
        out.display(),
        fs::metadata(&out)?.len()
    );
    for name in contents.keys() {
        println!("  {name}");
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fmi3_page_says_so_after_its_heading() {
        let page = with_fmi3_note("<body>\n<h1>M</h1>\n<p>as an FMI 2.0 FMU</p>").unwrap();
        assert!(
            page.starts_with("<body>\n<h1>M</h1>\n<p><strong>FMI 3.0 archive."),
            "{page}"
        );
        assert!(page.ends_with("<p>as an FMI 2.0 FMU</p>"));
        assert!(with_fmi3_note("<body>no heading</body>").is_err());
    }

    #[test]
    fn the_time_goes_after_the_generation_tool_once() {
        let xml = "<fmiModelDescription fmiVersion=\"2.0\" generationTool=\"t 1\" x=\"y\">";
        assert_eq!(
            stamp(xml, "2026-01-02T03:04:05Z").unwrap(),
            "<fmiModelDescription fmiVersion=\"2.0\" generationTool=\"t 1\" \
             generationDateAndTime=\"2026-01-02T03:04:05Z\" x=\"y\">"
        );
        let twice = stamp(xml, "2026-01-02T03:04:05Z").unwrap();
        assert!(stamp(&twice, "2027-01-01T00:00:00Z").is_err());
        assert!(stamp("<fmiModelDescription>", "2026-01-02T03:04:05Z").is_err());
    }
}
