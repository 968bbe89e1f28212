//! Results read back: a results CSV (a run's, or another tool's in FMPy's conventions) as a
//! trace.
//!
//! The format is what the master and `fmpy.util.write_csv` write: a header of quoted names,
//! `time` first; numbers (`0.25`, `1e-05`, `3`, `nan`), Booleans as `True`/`False`; and, in
//! the master's files only, String columns after the numbers, each cell quoted with embedded
//! quotes doubled (commas and line breaks inside a cell included), as Python's `csv` module
//! writes and reads them.

use anyhow::{Context, Result, anyhow, bail};
use cosim::results::Trace;
use std::path::Path;

/// A results file read back: its numbers as a trace, and its text (String) columns.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Results {
    /// The numeric columns, Booleans as 1 and 0.
    pub trace: Trace,
    /// Each text column's name and cells, one per row.
    pub texts: Vec<(String, Vec<String>)>,
}

/// Reads a results CSV as the master (and FMPy) writes one into a trace; text (String)
/// columns are left out (see [`read_results`]).
pub fn read_csv(path: &Path) -> Result<Trace> {
    read_results(path).map(|r| r.trace)
}

/// Reads a results CSV with its text columns: a column whose first cell is quoted holds text.
pub fn read_results(path: &Path) -> Result<Results> {
    let text = cosim::file::read_text(path, cosim::file::DATA_LIMIT)
        .with_context(|| format!("reading {}", path.display()))?;
    parse(&text).with_context(|| format!("reading {}", path.display()))
}

/// One field of a record: its text and whether it was quoted.
type Field = (String, bool);

/// The records of a CSV text, each with the line it starts on (1-based): fields separated by
/// commas, a quoted field running over commas, doubled quotes and line breaks.
fn records(text: &str) -> Result<Vec<(usize, Vec<Field>)>> {
    let mut out = Vec::new();
    let (mut fields, mut field, mut quoted) = (Vec::new(), String::new(), false);
    let (mut line, mut start_line) = (1usize, 1usize);
    let mut chars = text.chars().peekable();
    let mut in_quotes = false;
    while let Some(c) = chars.next() {
        if in_quotes {
            match c {
                '"' if chars.peek() == Some(&'"') => {
                    chars.next();
                    field.push('"');
                }
                '"' => in_quotes = false,
                c => {
                    if c == '\n' {
                        line += 1;
                    }
                    field.push(c);
                }
            }
            continue;
        }
        match c {
            '"' if field.trim().is_empty() && !quoted => {
                field.clear();
                quoted = true;
                in_quotes = true;
            }
            '"' => bail!("line {line}: a quote inside an unquoted field"),
            ',' => fields.push((std::mem::take(&mut field), std::mem::take(&mut quoted))),
            '\r' if chars.peek() == Some(&'\n') => {}
            '\n' => {
                fields.push((std::mem::take(&mut field), std::mem::take(&mut quoted)));
                out.push((start_line, std::mem::take(&mut fields)));
                line += 1;
                start_line = line;
            }
            c if quoted => {
                if !c.is_whitespace() {
                    bail!("line {line}: text after the closing quote of a field")
                }
            }
            c => field.push(c),
        }
    }
    if in_quotes {
        bail!("line {start_line}: a quoted field is not closed");
    }
    if !fields.is_empty() || !field.is_empty() || quoted {
        fields.push((field, quoted));
        out.push((start_line, fields));
    }
    // Blank lines (a trailing one, say) hold no row.
    out.retain(|(_, f)| !(f.len() == 1 && !f[0].1 && f[0].0.trim().is_empty()));
    Ok(out)
}

/// A numeric cell: a number as Rust and Python read it, or a Boolean as FMPy writes it.
fn number(cell: &str) -> Option<f64> {
    match cell.trim() {
        "True" | "true" => Some(1.0),
        "False" | "false" => Some(0.0),
        other => other.parse().ok(),
    }
}

fn parse(text: &str) -> Result<Results> {
    let mut records = records(text)?.into_iter();
    let (_, header) = records.next().ok_or_else(|| anyhow!("the file is empty"))?;
    let header: Vec<String> = header
        .into_iter()
        .map(|(h, quoted)| if quoted { h } else { h.trim().to_string() })
        .collect();
    if header.first().map(String::as_str) != Some("time") {
        bail!("the first column is not 'time'");
    }
    let rows: Vec<(usize, Vec<Field>)> = records.collect();
    // Text columns: quoted in the first row (the time column never is).
    let is_text: Vec<bool> = match rows.first() {
        Some((_, first)) => (0..header.len())
            .map(|i| i > 0 && first.get(i).is_some_and(|f| f.1))
            .collect(),
        None => vec![false; header.len()],
    };
    let numeric: Vec<String> = header
        .iter()
        .zip(&is_text)
        .skip(1)
        .filter(|(_, t)| !**t)
        .map(|(n, _)| n.clone())
        .collect();
    let mut trace = Trace::new(&numeric);
    let mut texts: Vec<(String, Vec<String>)> = header
        .iter()
        .zip(&is_text)
        .filter(|(_, t)| **t)
        .map(|(n, _)| (n.clone(), Vec::with_capacity(rows.len())))
        .collect();
    let mut row = Vec::with_capacity(numeric.len() + 1);
    for (line, fields) in rows {
        if fields.len() != header.len() {
            bail!(
                "line {line}: {} fields for {} columns",
                fields.len(),
                header.len()
            );
        }
        row.clear();
        let mut k = 0;
        for (i, (cell, quoted)) in fields.into_iter().enumerate() {
            if is_text[i] {
                texts[k].1.push(cell);
                k += 1;
                continue;
            }
            let v = number(&cell).filter(|_| !quoted).ok_or_else(|| {
                anyhow!(
                    "line {line}: '{cell}' in column '{}' is not a number",
                    header[i]
                )
            })?;
            row.push(v);
        }
        trace.push(&row).with_context(|| format!("line {line}"))?;
    }
    Ok(Results { trace, texts })
}

#[cfg(test)]
mod tests {
    use super::*;
    use cosim::results::{CellFormat, ResultSink};

    /// What the master writes reads back: Reals to the bit, Integers and Booleans as written,
    /// and Strings with commas, quotes, line breaks and no characters at all.
    #[test]
    fn the_written_format_reads_back_with_its_texts() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.csv");
        let names = ["x".to_string(), "n".to_string(), "on".to_string()];
        let text_names = ["say \"what\", then".to_string()];
        let mut sink = ResultSink::with_csv_columns(&names, &path, None, &text_names).unwrap();
        sink.set_column_formats(&[CellFormat::Real, CellFormat::Integer, CellFormat::Boolean])
            .unwrap();
        let rows = [
            [0.0, 0.1, 3.0, 1.0],
            [0.5, -1e-300, -2_147_483_648.0, 0.0],
            [1.0, f64::MAX, 2_147_483_647.0, 1.0],
        ];
        let strings = ["a,b", "say \"hi\"\nand go", ""];
        for (r, s) in rows.iter().zip(strings) {
            sink.texts = vec![s.to_string()];
            sink.record(r).unwrap();
        }
        sink.flush().unwrap();
        let written = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            written,
            "\"time\",\"x\",\"n\",\"on\",\"say \"\"what\"\", then\"\n\
             0.0,0.1,3,True,\"a,b\"\n\
             0.5,-1e-300,-2147483648,False,\"say \"\"hi\"\"\nand go\"\n\
             1.0,1.7976931348623157e+308,2147483647,True,\"\"\n"
        );
        let back = read_results(&path).unwrap();
        assert_eq!(back.trace.names(), ["time", "x", "n", "on"]);
        for (c, name) in back.trace.names().iter().enumerate() {
            let col = back.trace.column(name).unwrap();
            let want: Vec<f64> = rows.iter().map(|r| r[c]).collect();
            assert_eq!(
                col.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                want.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "{name}"
            );
        }
        assert_eq!(
            back.texts,
            [(
                text_names[0].clone(),
                strings.iter().map(|s| s.to_string()).collect()
            )]
        );
        assert_eq!(read_csv(&path).unwrap(), back.trace, "texts left out");
    }

    /// FMPy's `write_csv` of a result with a Real, an Integer and a Boolean column (the text
    /// as FMPy 0.3 writes it: Python's `str()` of each NumPy value).
    #[test]
    fn fmpys_own_file_reads() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fmpy.csv");
        std::fs::write(
            &path,
            "\"time\",\"h\",\"count\",\"flag\"\n0.0,1.0,0,False\n0.01,0.999509,3,True\n\
             1e-05,nan,-7,True\n",
        )
        .unwrap();
        let t = read_csv(&path).unwrap();
        assert_eq!(t.time(), [0.0, 0.01, 1e-5]);
        assert_eq!(t.column("count").unwrap(), [0.0, 3.0, -7.0]);
        assert_eq!(t.column("flag").unwrap(), [0.0, 1.0, 1.0]);
        assert!(t.column("h").unwrap()[2].is_nan());
    }

    #[test]
    fn malformed_files_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.csv");
        for (text, want) in [
            (
                "\"time\",\"x\"\n0,1\n1,2,3\n",
                "line 3: 3 fields for 2 columns",
            ),
            (
                "\"time\",\"x\"\n0,1\n1,yes\n",
                "line 3: 'yes' in column 'x'",
            ),
            (
                "\"time\",\"s\"\n0,\"open\n",
                "line 2: a quoted field is not closed",
            ),
            ("\"x\",\"time\"\n0,1\n", "the first column is not 'time'"),
        ] {
            std::fs::write(&path, text).unwrap();
            let e = format!("{:#}", read_csv(&path).unwrap_err());
            assert!(e.contains(want), "{e}");
        }
    }
}
