//! docs/experiment.md against the parser and the master: every example parses and runs, and
//! every key the parser knows is in the page's table.

mod common;
use common::{hil, require_fmus, text, workspace};
use experiment::Config;

fn page() -> String {
    std::fs::read_to_string(workspace().join("docs/experiment.md")).unwrap()
}

/// The page's ```toml blocks.
fn examples() -> Vec<String> {
    blocks("toml")
}

/// The page's blocks of `language`.
fn blocks(language: &str) -> Vec<String> {
    let page = page();
    let mut out = Vec::new();
    let mut rest = page.as_str();
    let fence = format!("```{language}\n");
    while let Some(at) = rest.find(&fence) {
        let body = &rest[at + fence.len()..];
        let end = body.find("```").unwrap();
        out.push(body[..end].to_string());
        rest = &body[end + 3..];
    }
    out
}

#[test]
fn every_input_file_example_parses() {
    let dir = tempfile::tempdir().unwrap();
    let examples = blocks("csv");
    assert!(!examples.is_empty());
    for (k, e) in examples.iter().enumerate() {
        let file = dir.path().join(format!("input{k}.csv"));
        std::fs::write(&file, e).unwrap();
        experiment::input::InputFile::read(&file).unwrap_or_else(|err| panic!("{err}\n{e}"));
    }
}

/// The page's input files drive the built-in loop (the paper's experiment) for 20 s.
#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn every_input_file_example_runs() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    for (k, e) in blocks("csv").iter().enumerate() {
        let file = dir.path().join(format!("input{k}.csv"));
        std::fs::write(&file, e).unwrap();
        let out = dir.path().join(format!("out{k}"));
        let o = hil(&[
            "simulate",
            "--stop",
            "20",
            "--input",
            file.to_str().unwrap(),
            "--no-plot",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "input {k}: {}\n{e}",
            text(&o.stderr)
        );
    }
}

/// The keys serde expects where `toml` puts an unknown one, from its own error message
/// ("unknown field `zz`, expected one of `a`, `b`" / "expected `a` or `b`").
fn keys_expected(toml: &str) -> Vec<String> {
    let err = Config::from_toml(toml, "probe").unwrap_err().to_string();
    let list = err
        .split("unknown field `zz`, expected ")
        .nth(1)
        .unwrap_or_else(|| panic!("no key list in: {err}"));
    list.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

#[test]
fn every_example_parses() {
    let examples = examples();
    assert!(examples.len() >= 3, "{}", examples.len());
    for (k, e) in examples.iter().enumerate() {
        Config::from_toml(e, &format!("example {k}")).unwrap_or_else(|err| panic!("{err}\n{e}"));
    }
}

#[test]
fn every_key_the_parser_knows_is_in_the_table() {
    let page = page();
    let table: Vec<&str> = page.lines().filter(|l| l.starts_with("| `")).collect();
    let fmu = "[fmus.a]\npath = \"a.fmu\"\n";
    for (section, toml) in [
        ("", format!("zz = 1\n{fmu}")),
        (
            "[fmus.NAME]",
            "[fmus.a]\npath = \"a.fmu\"\nzz = 1\n".to_string(),
        ),
        (
            "[[connections]]",
            format!("{fmu}[[connections]]\nfrom = \"a.x\"\nto = \"a.y\"\nzz = 1\n"),
        ),
        (
            "[[signals]]",
            format!("{fmu}[[signals]]\nname = \"s\"\ntimes = [0.0]\nvalues = [0.0]\nzz = 1\n"),
        ),
        (
            "[[axes]]",
            format!("{fmu}[[axes]]\nname = \"x\"\noutput = \"a.x\"\nreference = \"s\"\nzz = 1\n"),
        ),
        (
            "[[motors]]",
            format!("{fmu}[[motors]]\nname = \"u\"\nsignal = \"a.u\"\nzz = 1\n"),
        ),
        (
            "[[modes]]",
            format!("{fmu}[[modes]]\nlabel = \"m\"\nvalue = 1\nzz = 1\n"),
        ),
        (
            "[[live]]",
            format!("{fmu}[[live]]\ntitle = \"t\"\ncolumns = []\nzz = 1\n"),
        ),
    ] {
        let keys = keys_expected(&toml);
        assert!(keys.len() >= 2, "{section}: {keys:?}");
        for key in keys {
            let documented = table.iter().any(|row| {
                let cell = row.split('|').nth(1).unwrap_or_default();
                let in_section = section.is_empty() || cell.contains(section);
                in_section
                    && (cell.contains(&format!("`{key}`"))
                        || cell.contains(&format!("`[{key}]`"))
                        || cell.contains(&format!("`[[{key}]]`"))
                        || cell.contains(&format!("`[{key}.NAME]`")))
            });
            assert!(
                documented,
                "docs/experiment.md has no row for {section} `{key}`"
            );
        }
    }
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn every_example_runs() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let dist = workspace().join("dist");
    for (k, e) in examples().iter().enumerate() {
        let file = dir.path().join(format!("example{k}.toml"));
        std::fs::write(
            &file,
            e.replace("\"dist/", &format!("\"{}/", dist.display())),
        )
        .unwrap();
        let out = dir.path().join(format!("out{k}"));
        let o = hil(&[
            "simulate",
            "--config",
            file.to_str().unwrap(),
            "--no-plot",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "example {k}: {}\n{e}",
            text(&o.stderr)
        );
        assert!(out.join("results.csv").is_file());
    }
}
