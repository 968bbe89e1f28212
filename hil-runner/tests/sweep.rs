//! `hil-runner sweep` end to end on the packed FMUs: reproducible draws, shards that merge to
//! the bytes one process writes, rows that are what `simulate` scores for the same settings,
//! failures recorded without stopping the sweep, bad specs refused before any run.

mod common;

use common::{hil, json, require_fmus, text};
use std::path::Path;

fn write(dir: &Path, name: &str, body: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p.to_str().unwrap().to_string()
}

fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    (h, rows)
}

const SPEC: &str = r#"
modes = ["dob", "pd"]
samples = 3
seed = 11
stop_time = 3.0
[[vary]]
names = ["plant.a_psi", "plant.C_phi"]
dist = "uniform"
spread = 0.3
"#;

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn shards_merge_to_the_bytes_of_one_process_and_rows_are_what_simulate_scores() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let spec = write(dir.path(), "spec.toml", SPEC);
    let d = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let o = hil(&["sweep", &spec, "--jobs", "2", "--out", &d("one")]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for k in 0..3 {
        let shard = format!("{k}/3");
        let o = hil(&[
            "sweep",
            &spec,
            "--jobs",
            "1",
            "--shard",
            &shard,
            "--out",
            &d(&format!("s{k}")),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
    }
    let o = hil(&[
        "sweep",
        "merge",
        &d("s0"),
        &d("s1"),
        &d("s2"),
        "--out",
        &d("merged"),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for f in ["runs.csv", "summary.json"] {
        assert_eq!(
            std::fs::read(dir.path().join("one").join(f)).unwrap(),
            std::fs::read(dir.path().join("merged").join(f)).unwrap(),
            "{f} differs"
        );
    }
    // One fingerprint for the process and every shard (nothing of a shard's own in it).
    let fingerprint = |d: &str| json(&dir.path().join(d).join("sweep.json"))["fingerprint"].clone();
    assert!(fingerprint("one")["fmus"]["plant"].is_string());
    for d in ["s0", "s1", "s2", "merged"] {
        assert_eq!(fingerprint(d), fingerprint("one"), "{d}");
    }
    // A shard alone is not the sweep: merging two of three is refused, naming a missing run.
    let o = hil(&["sweep", "merge", &d("s0"), &d("s1"), "--out", &d("partial")]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("lack planned runs"),
        "{}",
        text(&o.stderr)
    );

    let (h, rows) = csv(&dir.path().join("one/runs.csv"));
    assert_eq!(rows.len(), 6);
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    // Runs 2d and 2d+1 are draw d in dob and pd, with the same values (a paired comparison);
    // each value within ±30 % of its Table II value.
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[col("index")], i.to_string());
        assert_eq!(r[col("draw")], (i / 2).to_string());
        assert_eq!(r[col("mode")], ["dob", "pd"][i % 2]);
        assert_eq!(r[col("status")], "ok", "{r:?}");
        for (name, table_ii) in [("plant.a_psi", 0.005435), ("plant.C_phi", 0.001)] {
            let v: f64 = r[col(name)].parse().unwrap();
            assert!((v / table_ii - 1.0).abs() <= 0.3, "{name} = {v}");
            assert_eq!(r[col(name)], rows[i - i % 2][col(name)]);
        }
    }
    assert_ne!(rows[0][col("plant.a_psi")], rows[2][col("plant.a_psi")]);
    // Run 3 (pd, draw 1) is what `simulate` scores with the same settings.
    let r = &rows[3];
    let sim = d("sim");
    let o = hil(&[
        "simulate",
        "--stop",
        "3",
        "--set",
        "controller.mode=pd",
        "--set",
        &format!("plant.a_psi={}", r[col("plant.a_psi")]),
        "--set",
        &format!("plant.C_phi={}", r[col("plant.C_phi")]),
        "--no-plot",
        "--out",
        &sim,
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let m = json(&Path::new(&sim).join("metrics.json"));
    for (column, value) in [
        ("psi.iae", &m["axes"]["psi"]["iae"]),
        (
            "phi.steady_state_error_pct",
            &m["axes"]["phi"]["steady_state_error_pct"],
        ),
        ("u2.strain", &m["motors"]["u2"]["strain"]),
    ] {
        let got: f64 = r[col(column)].parse().unwrap();
        assert_eq!(got, value.as_f64().unwrap(), "{column}");
    }
    // The summary's statistics are those of the rows.
    let s = json(&dir.path().join("one/summary.json"));
    let pd: Vec<f64> = rows
        .iter()
        .filter(|r| r[col("mode")] == "pd")
        .map(|r| r[col("psi.iae")].parse().unwrap())
        .collect();
    let mean = pd.iter().sum::<f64>() / 3.0;
    assert!((s["pd"]["metrics"]["psi.iae"]["mean"].as_f64().unwrap() - mean).abs() < 1e-12);
    assert_eq!(s["pd"]["runs"], 3);
    let max = pd.iter().cloned().fold(f64::MIN, f64::max);
    assert_eq!(s["pd"]["metrics"]["psi.iae"]["max"].as_f64().unwrap(), max);
    // pd never lifts the body off the stop in 3 s: none meets the 1.5 % criterion.
    assert_eq!(s["pd"]["meets_criterion_fraction"], 0.0);
    // The worst run (largest steady-state error) is run again with its figures.
    // (the first of equal ones: pd's elevation never leaves the stop, 100 % in every pd run)
    let e = |r: &Vec<String>| {
        let x: f64 = r[col("psi.steady_state_error_pct")].parse().unwrap();
        let y: f64 = r[col("phi.steady_state_error_pct")].parse().unwrap();
        x.max(y)
    };
    let worst = rows
        .iter()
        .fold(&rows[0], |w, r| if e(r) > e(w) { r } else { w });
    let w = json(&dir.path().join(format!(
        "one/worst/run-{}/metrics.json",
        worst[col("index")]
    )));
    assert_eq!(w["mode"], worst[col("mode")].as_str());
    let iae: f64 = worst[col("psi.iae")].parse().unwrap();
    assert_eq!(w["axes"]["psi"]["iae"].as_f64().unwrap(), iae);
    let figure = format!("one/worst/run-{}/elevation.png", worst[col("index")]);
    for f in [
        figure.as_str(),
        "one/sweep_steady_state.png",
        "one/sweep_figures.png",
        "one/sweep_boxes.png",
        "merged/sweep_boxes.png",
    ] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_failing_run_is_recorded_and_the_sweep_goes_on() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    // An initial elevation of 100 (rad or degrees: beyond the upper stop either way) is refused
    // by the plant when initialization ends.
    let spec = write(
        dir.path(),
        "spec.toml",
        "modes = [\"dob\"]\nstop_time = 1.0\n[[vary]]\nname = \"plant.psi0\"\ndist = \"grid\"\nvalues = [0.0, 100.0, -0.1]\n",
    );
    let out = dir.path().join("out");
    let o = hil(&["sweep", &spec, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (h, rows) = csv(&out.join("runs.csv"));
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let status: Vec<&str> = rows.iter().map(|r| r[col("status")].as_str()).collect();
    assert_eq!(status, ["ok", "failed", "ok"]);
    assert!(rows[1][col("message")].contains("psi0"), "{:?}", rows[1]);
    assert_eq!(rows[1][col("psi.iae")], "", "a failed run has no figures");
    let s = json(&out.join("summary.json"));
    assert_eq!(s["dob"]["failed"], 1);
    assert_eq!(s["dob"]["metrics"]["psi.iae"]["n"], 2);
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_bad_spec_is_refused_before_any_run_naming_the_item() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    for (body, want) in [
        (
            "[[vary]]\nname = \"plant.mass\"\ndist = \"uniform\"\nspread = 0.1\n",
            "'plant.mass' is no variable of the experiment",
        ),
        (
            "[[vary]]\nname = \"plant.a_phi\"\ndist = \"uniform\"\nspread = 1.2\n",
            "'plant.a_phi': uniform spread 1.2 around 0.002 spans",
        ),
        (
            "[[vary]]\nname = \"plant.psi\"\ndist = \"uniform\"\nspread = 0.1\n",
            "'plant.psi' is a Real Output; only Real parameters are varied",
        ),
        (
            "modes = [\"lqr\"]\n",
            "mode 'lqr' is not one of the experiment's (dob, pd, pid)",
        ),
        (
            // plant.phi0 starts at 0: ± 10 % of it is nothing.
            "[[vary]]\nname = \"plant.phi0\"\ndist = \"uniform\"\nspread = 0.1\n",
            "'plant.phi0': a relative spread of a parameter whose nominal value is 0 varies \
             nothing: give `absolute = true`",
        ),
        (
            // Within the limit per mode, past it in the experiment's three modes.
            "samples = 4000000\n",
            "4000000 draws × 3 modes is more than the limit of 10000000 runs",
        ),
    ] {
        let spec = write(dir.path(), "bad.toml", body);
        let out = dir.path().join("out");
        let o = hil(&["sweep", &spec, "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(1), "{body}");
        assert!(
            text(&o.stderr).contains(want),
            "{body}: {}",
            text(&o.stderr)
        );
        assert!(
            !out.exists(),
            "{body}: nothing is written before validation passes"
        );
    }
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn the_shipped_table_ii_spec_runs_a_slice() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // 3000 planned runs (draw d, mode m: index 3d + m); shard 5/1000 is runs 5, 1005 and
    // 2005: draw 1 in pid, draw 335 in dob, draw 668 in pd.
    let o = hil(&[
        "sweep",
        "examples/sweep-table2.toml",
        "--shard",
        "5/1000",
        "--stop",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (h, rows) = csv(&out.join("runs.csv"));
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let idx: Vec<&str> = rows.iter().map(|r| r[col("index")].as_str()).collect();
    assert_eq!(idx, ["5", "1005", "2005"]);
    let modes: Vec<&str> = rows.iter().map(|r| r[col("mode")].as_str()).collect();
    assert_eq!(modes, ["pid", "dob", "pd"]);
    let draws: Vec<&str> = rows.iter().map(|r| r[col("draw")].as_str()).collect();
    assert_eq!(draws, ["1", "335", "668"]);
    assert!(rows.iter().all(|r| r[col("status")] == "ok"), "{rows:?}");
    assert_eq!(h.iter().filter(|c| c.starts_with("plant.")).count(), 18);
    let meta = json(&out.join("sweep.json"));
    assert_eq!(
        (meta["planned_runs"].as_u64(), meta["shard"].as_str()),
        (Some(3000), Some("5/1000"))
    );
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn ctrl_c_stops_the_sweep_with_every_finished_run_written() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    // 400 runs of 10 s: far more than finish in the second before the interrupt.
    let spec = write(
        dir.path(),
        "spec.toml",
        "modes = [\"dob\"]\nsamples = 400\nstop_time = 10.0\n[[vary]]\nname = \"plant.a_psi\"\ndist = \"uniform\"\nspread = 0.1\n",
    );
    let out = dir.path().join("out");
    let child = common::command(&[
        "sweep",
        &spec,
        "--jobs",
        "2",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ])
    .stdout(std::process::Stdio::null())
    .stderr(std::process::Stdio::piped())
    .spawn()
    .unwrap();
    // Interrupt once some runs are in the partial file.
    let partial = out.join("runs.csv.partial");
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&partial).map_or(0, |t| t.lines().count()) < 3 {
        assert!(
            started.elapsed().as_secs() < 60,
            "no run finished within 60 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", text(&o.stderr));
    let (_, rows) = csv(&out.join("runs.csv"));
    assert!(!rows.is_empty() && rows.len() < 400, "{} rows", rows.len());
    let indices: Vec<u64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
    assert!(indices.windows(2).all(|w| w[0] < w[1]), "sorted by index");
    let meta = json(&out.join("sweep.json"));
    assert_eq!(meta["interrupted"], true);
    assert_eq!(meta["runs"].as_u64(), Some(rows.len() as u64));
    assert_eq!(meta["partial"], true);
    assert_eq!(meta["missing_runs"].as_u64(), Some(400 - rows.len() as u64));
    assert!(!partial.exists());
    let s = json(&out.join("summary.json"));
    assert_eq!(s["dob"]["runs"].as_u64(), Some(rows.len() as u64));
    assert_eq!(s["dob"]["partial"], true);
    assert_eq!(
        s["dob"]["missing_runs"].as_u64(),
        Some(400 - rows.len() as u64)
    );
}

/// The plant archive with `canBeInstantiatedOnlyOncePerProcess="true"` on its interfaces,
/// unpacked into `dir/plant` and packed again as `dir/plant.fmu`.
fn once_per_process_plant(dir: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let [plant, _] = require_fmus();
    let unpacked = dir.join("plant");
    zip::ZipArchive::new(std::fs::File::open(plant).unwrap())
        .unwrap()
        .extract(&unpacked)
        .unwrap();
    let md = unpacked.join("modelDescription.xml");
    let xml = std::fs::read_to_string(&md).unwrap();
    let marked = xml.replacen(
        "<CoSimulation",
        "<CoSimulation canBeInstantiatedOnlyOncePerProcess=\"true\"",
        1,
    );
    assert_ne!(marked, xml, "no <CoSimulation> element");
    std::fs::write(&md, marked).unwrap();
    let archive = dir.join("plant.fmu");
    let mut w = zip::ZipWriter::new(std::fs::File::create(&archive).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    for entry in walk(&unpacked) {
        let name = entry
            .strip_prefix(&unpacked)
            .unwrap()
            .to_str()
            .unwrap()
            .to_string();
        w.start_file(name, opts).unwrap();
        std::io::copy(&mut std::fs::File::open(&entry).unwrap(), &mut w).unwrap();
    }
    w.finish().unwrap();
    (archive, unpacked)
}

fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// A plant that allows one instance per process: from its archive every worker gets a copy of
/// its own and the rows are those of one worker; from a directory (one library) the sweep runs
/// on one worker and says why.
#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn an_fmu_that_allows_one_instance_per_process_still_sweeps_on_every_worker() {
    let [_, controller] = require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let (archive, unpacked) = once_per_process_plant(dir.path());
    let paper = std::fs::read_to_string(common::workspace().join("examples/paper.toml")).unwrap();
    let config = |plant: &Path, name: &str| {
        let body = paper
            .replace(
                "\"../dist/CE150Plant.fmu\"",
                &format!("{:?}", plant.to_str().unwrap()),
            )
            .replace(
                "\"../dist/DOBController.fmu\"",
                &format!("{:?}", controller.to_str().unwrap()),
            );
        assert_ne!(
            body, paper,
            "examples/paper.toml no longer names the dist FMUs"
        );
        write(dir.path(), name, &body)
    };
    let spec = |cfg: &str, name: &str| {
        write(
            dir.path(),
            name,
            &format!(
                "config = {cfg:?}\n{}",
                SPEC.replace("samples = 3", "samples = 2")
            ),
        )
    };
    let from_archive = spec(&config(&archive, "archive.toml"), "archive-spec.toml");
    let from_dir = spec(&config(&unpacked, "dir.toml"), "dir-spec.toml");
    let d = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let run = |spec: &str, jobs: &str, out: &str| {
        let o = hil(&["sweep", spec, "--jobs", jobs, "--no-plot", "--out", &d(out)]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let (h, rows) = csv(&dir.path().join(out).join("runs.csv"));
        let status = h.iter().position(|c| c == "status").unwrap();
        assert!(
            rows.iter().all(|r| r[status] == "ok"),
            "a run failed: {rows:?}\n{}",
            text(&o.stderr)
        );
        (
            text(&o.stderr),
            std::fs::read(dir.path().join(out).join("runs.csv")).unwrap(),
        )
    };
    let (_, one) = run(&from_archive, "1", "a1");
    let (_, two) = run(&from_archive, "2", "a2");
    assert_eq!(one, two, "runs.csv on 2 workers differs from 1 worker");
    let (stderr, from_directory) = run(&from_dir, "2", "d2");
    assert!(
        stderr.contains("canBeInstantiatedOnlyOncePerProcess") && stderr.contains("1 worker"),
        "{stderr}"
    );
    assert_eq!(one, from_directory);
}

/// Four runs of a second: draws 0 and 1 in dob (runs 0, 2: shard 0/2) and pd (runs 1, 3:
/// shard 1/2).
const SMALL: &str = r#"
modes = ["dob", "pd"]
samples = 2
seed = 3
stop_time = 1.0
[[vary]]
name = "plant.a_psi"
dist = "uniform"
spread = 0.3
"#;

/// Runs `sweep SPEC --shard K/2` with `extra` options into `dir/out`; returns that path.
fn shard(dir: &Path, spec: &str, k: u32, extra: &[&str], out: &str) -> String {
    let out = dir.join(out).to_str().unwrap().to_string();
    let shard = format!("{k}/2");
    let mut args = vec!["sweep", spec, "--shard", &shard, "--no-plot", "--out", &out];
    args.extend(extra);
    let o = hil(&args);
    assert!(o.status.success(), "{args:?}: {}", text(&o.stderr));
    out
}

/// `sweep merge DIRS... --out OUT [extra]`.
fn merge(dirs: &[&str], out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["sweep", "merge"];
    args.extend(dirs);
    args.extend(["--out", out.to_str().unwrap()]);
    args.extend(extra);
    hil(&args)
}

/// A copy of the shard directory `from` at `to`.
fn copy_shard(from: &str, to: &Path) -> String {
    std::fs::create_dir_all(to).unwrap();
    for f in ["runs.csv", "sweep.json", "summary.json"] {
        std::fs::copy(Path::new(from).join(f), to.join(f)).unwrap();
    }
    to.to_str().unwrap().to_string()
}

/// Rewrites `dir/runs.csv` with `edit` applied to its rows (header aside).
fn edit_rows(dir: &str, edit: impl FnOnce(&[String], &mut Vec<Vec<String>>)) {
    let path = Path::new(dir).join("runs.csv");
    let (h, mut rows) = csv(&path);
    edit(&h, &mut rows);
    let mut w = csv::Writer::from_path(&path).unwrap();
    w.write_record(&h).unwrap();
    for r in &rows {
        w.write_record(r).unwrap();
    }
    w.flush().unwrap();
}

/// Shards run with another spec, other options or another FMU are of another sweep: merge
/// refuses them, naming what differs and both values; the same FMUs at other paths merge.
#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn merge_refuses_shards_of_other_settings_naming_what_differs() {
    let fmus = require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let spec = write(dir.path(), "spec.toml", SMALL);
    let s0 = shard(dir.path(), &spec, 0, &[], "s0");
    let s1 = shard(dir.path(), &spec, 1, &[], "s1");
    let out = dir.path().join("merged");
    let o = merge(&[&s0, &s1], &out, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // The same FMUs copied elsewhere (another node's paths): one sweep.
    let elsewhere = dir.path().join("elsewhere");
    std::fs::create_dir(&elsewhere).unwrap();
    let copies = fmus.map(|f| {
        let c = elsewhere.join(f.file_name().unwrap());
        std::fs::copy(&f, &c).unwrap();
        c.to_str().unwrap().to_string()
    });
    let moved = shard(
        dir.path(),
        &spec,
        1,
        &["--plant", &copies[0], "--controller", &copies[1]],
        "moved",
    );
    let o = merge(&[&s0, &moved], &dir.path().join("m-moved"), &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // Another plant archive: the same variables, a changed modelDescription.xml.
    let (other_plant, _) = once_per_process_plant(dir.path());
    let other_plant = other_plant.to_str().unwrap().to_string();
    for (k, (extra, want)) in [
        (
            vec!["--stop", "0.6"],
            "was run with --stop 0.6, {s0} with no --stop (the spec's or the experiment's stop \
             time)",
        ),
        (
            vec!["--set", "plant.tau_g=0.09"],
            "was run with --set plant.tau_g=0.09, {s0} with no --set",
        ),
        (
            vec!["--mismatch", "0.3"],
            "was run with --mismatch 0.3, {s0} with no --mismatch",
        ),
        (
            vec!["--interface", "me"],
            "was run with --interface me, {s0} with no --interface",
        ),
        (
            vec!["--plant", &other_plant],
            "as 'plant', {s0} with an FMU of SHA-256",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let v = shard(dir.path(), &spec, 1, &extra, &format!("v{k}"));
        let out = dir.path().join(format!("m{k}"));
        let o = merge(&[&s0, &v], &out, &[]);
        assert_eq!(o.status.code(), Some(1), "{extra:?}");
        let e = text(&o.stderr);
        assert!(
            e.contains(&format!("{v} is not a shard of the sweep {s0} is: {v} "))
                && e.contains(&want.replace("{s0}", &s0)),
            "{extra:?}: {e}"
        );
        assert!(!out.exists(), "{extra:?}: nothing is written");
    }
    // The spec's spread edited after shard 0 ran.
    write(dir.path(), "spec.toml", &SMALL.replace("0.3", "0.2"));
    let edited = shard(dir.path(), &spec, 1, &[], "edited");
    let o = merge(&[&s0, &edited], &dir.path().join("m-edited"), &[]);
    assert_eq!(o.status.code(), Some(1));
    let sha = |t: &str| {
        use sha2::Digest;
        let h = sha2::Sha256::digest(t.as_bytes());
        h.iter().map(|b| format!("{b:02x}")).collect::<String>()
    };
    assert!(
        text(&o.stderr).contains(&format!(
            "{edited} was run with a spec file of SHA-256 {}, {s0} with a spec file of SHA-256 {}",
            sha(&SMALL.replace("0.3", "0.2")),
            sha(SMALL)
        )),
        "{}",
        text(&o.stderr)
    );
    // A parameter set beside an .ssd, edited between the shards: the same files are named,
    // what they read differs.
    let ssp = dir.path().join("p.ssp");
    let o = hil(&[
        "export-ssp",
        "--set",
        "plant.tau_g=0.071",
        ssp.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let unpacked = dir.path().join("p");
    zip::ZipArchive::new(std::fs::File::open(&ssp).unwrap())
        .unwrap()
        .extract(&unpacked)
        .unwrap();
    let ssd = unpacked.join("SystemStructure.ssd");
    let ssd = ssd.to_str().unwrap();
    let no_modes = write(
        dir.path(),
        "ssd-spec.toml",
        &SMALL.replace("modes = [\"dob\", \"pd\"]", ""),
    );
    let a = shard(dir.path(), &no_modes, 0, &["--ssp", ssd], "ssd0");
    let ssv = unpacked.join("resources/plant.ssv");
    let set = std::fs::read_to_string(&ssv).unwrap();
    assert!(set.contains("\"0.071\""), "{set}");
    std::fs::write(&ssv, set.replace("\"0.071\"", "\"0.072\"")).unwrap();
    let b = shard(dir.path(), &no_modes, 1, &["--ssp", ssd], "ssd1");
    let o = merge(&[&a, &b], &dir.path().join("m-ssd"), &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("with the experiment resolved to SHA-256")
            && text(&o.stderr).contains("a file they read, such as an SSD's parameter set"),
        "{}",
        text(&o.stderr)
    );
}

/// Every row must be the planned run of its index, in its shard: refused naming the file and
/// line otherwise.
#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn merge_refuses_a_row_that_is_not_the_planned_run_of_its_index() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let spec = write(dir.path(), "spec.toml", SMALL);
    let s0 = shard(dir.path(), &spec, 0, &[], "s0");
    let s1 = shard(dir.path(), &spec, 1, &[], "s1");
    type Edit = fn(&[String], &mut Vec<Vec<String>>);
    let edits: [(Edit, &str); 5] = [
        (
            // One more row, with an index past the plan.
            |h, rows| {
                let mut extra = rows[0].clone();
                extra[pos(h, "index")] = "999".into();
                rows.push(extra);
            },
            "line 4: run 999 is outside the plan of 4 runs (indices 0 to 3)",
        ),
        (
            |h, rows| rows[0][pos(h, "mode")] = "pid".into(),
            "line 2: run 1 is in mode 'pd' in the plan, not 'pid'",
        ),
        (
            |h, rows| rows[1][pos(h, "draw")] = "0".into(),
            "line 3: run 3 is draw 1 of the plan (index = draw × 2 modes + mode), not draw 0",
        ),
        (
            // Run 2 is draw 1 in dob: a run of shard 0/2.
            |h, rows| {
                rows[0][pos(h, "index")] = "2".into();
                rows[0][pos(h, "mode")] = "dob".into();
                rows[0][pos(h, "draw")] = "1".into();
            },
            "line 2: run 2 is not of shard 1/2 (its index modulo 2 is 0)",
        ),
        (
            |h, rows| rows[1][pos(h, "seed")] = "4".into(),
            "line 3: run 3 names seed 4, the sweep's is 3",
        ),
    ];
    for (k, (edit, want)) in edits.into_iter().enumerate() {
        let bad = copy_shard(&s1, &dir.path().join(format!("bad{k}")));
        edit_rows(&bad, edit);
        let out = dir.path().join(format!("m{k}"));
        let o = merge(&[&s0, &bad], &out, &[]);
        assert_eq!(o.status.code(), Some(1), "{want}");
        let e = text(&o.stderr);
        assert!(e.contains(&format!("{bad}/runs.csv {want}")), "{e}");
        assert!(!out.exists());
    }
    // One shard given twice.
    let again = copy_shard(&s0, &dir.path().join("again"));
    let o = merge(&[&s0, &s1, &again], &dir.path().join("m-again"), &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains(&format!("run 0 is in {s0} and in {again}")),
        "{}",
        text(&o.stderr)
    );
}

fn pos(h: &[String], name: &str) -> usize {
    h.iter().position(|c| c == name).unwrap()
}

/// An interrupted shard or one not given leaves runs missing: refused, unless `--partial`
/// asks for what there is; then summary.json and sweep.json say how many runs are missing.
#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn runs_missing_are_merged_only_with_partial_which_the_files_record() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let spec = write(dir.path(), "spec.toml", SMALL);
    let s0 = shard(dir.path(), &spec, 0, &[], "s0");
    let s1 = shard(dir.path(), &spec, 1, &[], "s1");
    // Shard 1 as an interruption leaves it: run 3 not finished, sweep.json saying so.
    let cut = copy_shard(&s1, &dir.path().join("cut"));
    edit_rows(&cut, |_, rows| {
        rows.pop();
    });
    let meta_path = Path::new(&cut).join("sweep.json");
    let mut meta = json(&meta_path);
    meta["interrupted"] = true.into();
    meta["runs"] = 1.into();
    meta["missing_runs"] = 1.into();
    meta["partial"] = true.into();
    std::fs::write(&meta_path, meta.to_string()).unwrap();
    let out = dir.path().join("m");
    let o = merge(&[&s0, &cut], &out, &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains(&format!(
            "{cut} was interrupted (1 of its runs missing): run that shard again, or give \
             --partial"
        )),
        "{}",
        text(&o.stderr)
    );
    assert!(!out.exists());
    let o = merge(&[&s0, &cut], &out, &["--partial"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("partial: 1 of the 4 planned runs missing"),
        "{}",
        text(&o.stderr)
    );
    let s = json(&out.join("summary.json"));
    assert_eq!(
        (
            &s["pd"]["partial"],
            &s["pd"]["missing_runs"],
            &s["pd"]["runs"]
        ),
        (&true.into(), &1.into(), &1.into())
    );
    assert!(s["dob"].get("partial").is_none(), "{}", s["dob"]);
    // pd's statistics are those of its one row (run 1).
    let (h, rows) = csv(&Path::new(&cut).join("runs.csv"));
    let iae: f64 = rows[0][pos(&h, "psi.iae")].parse().unwrap();
    assert_eq!(s["pd"]["metrics"]["psi.iae"]["mean"].as_f64(), Some(iae));
    assert_eq!(s["pd"]["metrics"]["psi.iae"]["n"], 1);
    let m = json(&out.join("sweep.json"));
    assert_eq!(
        (
            &m["partial"],
            &m["missing_runs"],
            &m["interrupted"],
            &m["runs"]
        ),
        (&true.into(), &1.into(), &true.into(), &3.into())
    );
    // Shard 1 not given at all: pd has no run.
    let out = dir.path().join("alone");
    let o = merge(&[&s0], &out, &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("lack planned runs (2 of 4; first missing: [1, 3])"),
        "{}",
        text(&o.stderr)
    );
    let o = merge(&[&s0], &out, &["--partial"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = json(&out.join("summary.json"));
    assert_eq!(
        (&s["pd"]["runs"], &s["pd"]["missing_runs"]),
        (&0.into(), &2.into())
    );
    assert!(s["pd"]["failed_fraction"].is_null());
    assert_eq!(s["dob"]["runs"], 2);
    // A complete merge writes neither key.
    let out = dir.path().join("whole");
    let o = merge(&[&s0, &s1], &out, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let m = json(&out.join("sweep.json"));
    assert_eq!(
        (&m["partial"], &m["missing_runs"]),
        (&false.into(), &0.into())
    );
    let s = json(&out.join("summary.json"));
    assert!(s["pd"].get("partial").is_none());
}

/// Specs that would exhaust memory or run nothing are refused before the experiment is
/// loaded, naming the fix.
#[test]
fn a_spec_that_cannot_be_planned_is_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let grid: String = (1..=9)
        .map(|k| {
            format!("[[vary]]\nname = \"plant.x{k}\"\ndist = \"grid\"\nvalues = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]\n")
        })
        .collect();
    for (spec, want) in [
        (
            "/dev/zero".to_string(),
            "sweep spec /dev/zero: not a regular file".to_string(),
        ),
        (
            write(dir.path(), "none.toml", "modes = []\n"),
            "modes = []: name at least one mode".into(),
        ),
        (
            write(dir.path(), "twice.toml", "modes = [\"dob\", \"dob\"]\n"),
            "'dob' is listed twice".into(),
        ),
        (
            write(dir.path(), "huge.toml", "samples = 6148914691236517206\n"),
            "6148914691236517206 samples is more than the limit of 10000000 runs".into(),
        ),
        (
            write(dir.path(), "grid.toml", &grid),
            "the grids have more than 10000000 points".into(),
        ),
    ] {
        let o = hil(&["sweep", &spec, "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(1), "{spec}");
        assert!(
            text(&o.stderr).contains(&want),
            "{spec}: {}",
            text(&o.stderr)
        );
        assert!(!out.exists());
    }
}
