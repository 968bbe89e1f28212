//! Every file `hil-runner` reads whole is bounded: a settings file (experiment, parameter
//! file, wiring, an SSD or SSV in a package) at most `cosim::file::SETTINGS_LIMIT`, a data
//! table (`--input`, `identify --data`) at most `cosim::file::DATA_LIMIT`, and a device, FIFO
//! or directory refused unread. Each refusal names the file. The commands run with their heap
//! limited, so that a reader that would read `/dev/zero` until memory runs out fails here
//! at once instead of taking the machine with it.

mod common;

use common::{text, workspace};
use cosim::file::{SETTINGS_LIMIT, human_bytes};
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Command, Output};

/// Runs the binary with its data segment (heap) limited to 256 MB.
fn limited(args: &[&str]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hil-runner"));
    cmd.current_dir(workspace())
        .args(args)
        .env("RUST_BACKTRACE", "0");
    // SAFETY: setrlimit is async-signal-safe and only limits the child.
    unsafe {
        cmd.pre_exec(|| {
            let limit = libc::rlimit {
                rlim_cur: 256 << 20,
                rlim_max: 256 << 20,
            };
            if libc::setrlimit(libc::RLIMIT_DATA, &limit) == 0 {
                Ok(())
            } else {
                Err(std::io::Error::last_os_error())
            }
        });
    }
    cmd.output().expect("hil-runner runs")
}

/// The command was refused with exit status 1 and a message containing each of `wants`.
fn refused(o: &Output, wants: &[&str]) {
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{wants:?}: {err}");
    for w in wants {
        assert!(err.contains(w), "{w:?} in: {err}");
    }
}

const ENDLESS: &str =
    "not a regular file (a pipe, a socket or a device): only a regular file is read";

#[test]
fn a_file_that_never_ends_is_refused_by_every_reader_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    let cases: [(&[&str], &str); 5] = [
        (
            &["simulate", "--config", "/dev/zero"],
            "cannot read /dev/zero",
        ),
        (
            &["simulate", "--params", "/dev/zero"],
            "reading parameter file /dev/zero",
        ),
        (
            &["simulate", "--input", "/dev/zero"],
            "input file /dev/zero",
        ),
        (
            &[
                "identify",
                "--data",
                "/dev/zero",
                "--param",
                "a_psi=0.003:0.009",
            ],
            "data /dev/zero",
        ),
        (
            &[
                "hil",
                "--device",
                "emulated",
                "--no-supervisor",
                "--wiring",
                "/dev/zero",
            ],
            "cannot read /dev/zero",
        ),
    ];
    for (args, names) in cases {
        let mut args = args.to_vec();
        args.extend(["--out", out]);
        refused(&limited(&args), &[names, ENDLESS]);
    }
}

/// An SSP package (zip) of `files` at `path`.
fn package(path: &Path, files: &[(&str, &[u8])]) {
    use std::io::Write;
    let mut w = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    for (name, bytes) in files {
        w.start_file(*name, opts).unwrap();
        w.write_all(bytes).unwrap();
    }
    w.finish().unwrap();
}

/// A system of one component bound to `resources/p.ssv`; `pad` spaces before its root.
fn ssd(pad: usize) -> Vec<u8> {
    let mut s = " ".repeat(pad);
    s.push_str(
        r#"<ssd:SystemStructureDescription version="1.0" name="s"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription">
  <ssd:System name="s">
    <ssd:Elements>
      <ssd:Component name="a" source="resources/a.fmu" implementation="CoSimulation">
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="resources/p.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
</ssd:SystemStructureDescription>
"#,
    );
    s.into_bytes()
}

#[test]
fn an_ssd_or_ssv_past_the_settings_limit_is_refused_naming_it_and_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    // Spaces compress to almost nothing: a small package that inflates past the limit.
    let big = SETTINGS_LIMIT as usize + 1;
    let limit = format!(
        "more than the {} this reader takes",
        human_bytes(SETTINGS_LIMIT)
    );
    let ssp = dir.path().join("big-ssd.ssp");
    package(
        &ssp,
        &[("SystemStructure.ssd", &ssd(big)), ("resources/a.fmu", b"")],
    );
    let shown = format!("{}!SystemStructure.ssd: cannot read it:", ssp.display());
    refused(
        &limited(&["simulate", "--ssp", ssp.to_str().unwrap()]),
        &[&shown, &limit],
    );
    let ssv = format!("{}<ssv:ParameterSet/>", " ".repeat(big));
    let ssp = dir.path().join("big-ssv.ssp");
    package(
        &ssp,
        &[
            ("SystemStructure.ssd", &ssd(0)),
            ("resources/a.fmu", b""),
            ("resources/p.ssv", ssv.as_bytes()),
        ],
    );
    refused(
        &limited(&["simulate", "--ssp", ssp.to_str().unwrap()]),
        &[
            "SystemStructure.ssd line 7: cannot read 'resources/p.ssv'",
            &limit,
        ],
    );
    // A bare .ssd that is a device.
    let endless = dir.path().join("endless.ssd");
    std::os::unix::fs::symlink("/dev/zero", &endless).unwrap();
    refused(
        &limited(&["simulate", "--ssp", endless.to_str().unwrap()]),
        &[&format!("{}: cannot read it", endless.display()), ENDLESS],
    );
}

/// However often an SSD binds a parameter file, the files it reads stay bounded: each binding
/// reads its file again, and together they may hold `PARAMETER_FILES_LIMIT` (64 MiB).
#[test]
fn parameter_files_bound_again_and_again_are_refused_past_their_joint_limit() {
    let dir = tempfile::tempdir().unwrap();
    // 1.5 MiB a file: the 43rd binding brings them to 64.5 MiB.
    let ssv = format!(
        "{}<ssv:ParameterSet version=\"1.0\" name=\"p\" \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\">\
         <ssv:Parameters/></ssv:ParameterSet>",
        " ".repeat(3 << 19)
    );
    let bindings = "          <ssd:ParameterBinding source=\"resources/p.ssv\"/>\n".repeat(50);
    let ssd = String::from_utf8(ssd(0)).unwrap().replace(
        "          <ssd:ParameterBinding source=\"resources/p.ssv\"/>\n",
        &bindings,
    );
    let ssp = dir.path().join("rebound.ssp");
    package(
        &ssp,
        &[
            ("SystemStructure.ssd", ssd.as_bytes()),
            ("resources/a.fmu", b""),
            ("resources/p.ssv", ssv.as_bytes()),
        ],
    );
    // Bindings from line 7 on: the 43rd on line 49.
    refused(
        &limited(&["simulate", "--ssp", ssp.to_str().unwrap()]),
        &[
            "SystemStructure.ssd line 49: the parameter files bound up to 'resources/p.ssv' \
             hold 64.5 MiB together, more than the 64.0 MiB this reader takes (a file bound \
             twice counts twice)",
        ],
    );
}
