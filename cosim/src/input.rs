//! Input files in FMPy's and fmusim's format: a CSV whose first column is `time` and whose
//! other columns drive inputs (FMPy names a variable alone; an experiment of several units
//! names `instance.variable`).
//!
//! Rows at one time twice make a jump, as FMPy writes them. Between rows a column is read
//! as its inputs' variability requires (see [`crate::signal::InterpolationRule`]).
//!
//! A header may give a column's unit after its name in brackets, `psi_ref [deg]` (FMPy reads
//! no units: its columns are in the variables' units, as a column without one is here).

use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A parsed input file: one value per column and row.
#[derive(Debug, Clone, PartialEq)]
pub struct InputFile {
    pub path: PathBuf,
    /// The column names after `time`, without their units.
    pub names: Vec<String>,
    /// The unit of each column that its header gives (`psi_ref [deg]`), else `None`.
    pub units: Vec<Option<String>>,
    pub times: Vec<f64>,
    /// The file's line of each row (`lines[i]` holds `times[i]`), for messages about a value.
    pub lines: Arc<[u64]>,
    /// `columns[j][i]`: column `j` at `times[i]`.
    pub columns: Vec<Vec<f64>>,
}

/// A header cell as its name and the unit in brackets after it, if any: `psi_ref [deg]`.
fn name_and_unit(cell: &str) -> Result<(String, Option<String>), String> {
    let Some(open) = cell.find('[') else {
        return match cell.contains(']') {
            true => Err(format!("'{cell}' has a ']' without a '['")),
            false => Ok((cell.to_string(), None)),
        };
    };
    let (name, rest) = (cell[..open].trim_end(), &cell[open + 1..]);
    match rest.strip_suffix(']') {
        Some(unit) if !unit.contains(['[', ']']) && !name.is_empty() => {
            Ok((name.to_string(), Some(unit.trim().to_string())))
        }
        _ => Err(format!(
            "'{cell}' is not a name followed by its unit in brackets ('psi_ref [deg]')"
        )),
    }
}

/// A cell as a number: a decimal or `true`/`false` (Boolean inputs).
fn number(cell: &str) -> Option<f64> {
    match cell {
        "true" | "True" => Some(1.0),
        "false" | "False" => Some(0.0),
        _ => cell.parse::<f64>().ok().filter(|v| v.is_finite()),
    }
}

impl InputFile {
    /// Reads `path`; every problem names the file, and the line and column where it lies.
    pub fn read(path: &Path) -> Result<InputFile, String> {
        let at = |what: String| format!("input file {}: {what}", path.display());
        let file = crate::file::open_limited(path, crate::file::DATA_LIMIT)
            .map_err(|e| at(e.to_string()))?;
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(file);
        let header = reader.headers().map_err(|e| at(e.to_string()))?.clone();
        let mut names: Vec<String> = header.iter().map(str::to_string).collect();
        if names.first().map(String::as_str) != Some("time") {
            return Err(at(format!(
                "line 1: the first column must be 'time', not '{}'",
                names.first().map(String::as_str).unwrap_or("")
            )));
        }
        names.remove(0);
        if names.is_empty() {
            return Err(at("line 1: no column after 'time' to drive an input".into()));
        }
        let mut units = Vec::with_capacity(names.len());
        for (j, n) in names.iter_mut().enumerate() {
            let (name, unit) =
                name_and_unit(n).map_err(|e| at(format!("line 1, column {}: {e}", j + 2)))?;
            *n = name;
            units.push(unit);
        }
        let mut seen = std::collections::HashSet::with_capacity(names.len());
        for (j, n) in names.iter().enumerate() {
            if n.is_empty() {
                return Err(at(format!("line 1: column {} has no name", j + 2)));
            }
            if !seen.insert(n.as_str()) {
                return Err(at(format!("line 1: two columns are named '{n}'")));
            }
        }
        let mut times = Vec::new();
        let mut lines = Vec::new();
        let mut columns = vec![Vec::new(); names.len()];
        for record in reader.records() {
            let record = record.map_err(|e| at(e.to_string()))?;
            let line = record.position().map_or(0, |p| p.line());
            if record.len() != names.len() + 1 {
                return Err(at(format!(
                    "line {line}: {} fields, but the header names {}",
                    record.len(),
                    names.len() + 1
                )));
            }
            let cell = |k: usize| {
                let text = &record[k];
                let name = if k == 0 { "time" } else { &names[k - 1] };
                number(text).ok_or_else(|| {
                    at(format!(
                        "line {line}, column '{name}': '{text}' is not a finite number"
                    ))
                })
            };
            let t = cell(0)?;
            if let Some(&last) = times.last()
                && t < last
            {
                return Err(at(format!(
                    "line {line}: time {t} is before the previous row's {last}"
                )));
            }
            times.push(t);
            lines.push(line);
            for (j, column) in columns.iter_mut().enumerate() {
                column.push(cell(j + 1)?);
            }
        }
        if times.is_empty() {
            return Err(at("no rows after the header".into()));
        }
        Ok(InputFile {
            path: path.to_path_buf(),
            names,
            units,
            times,
            lines: lines.into(),
            columns,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn file(text: &str) -> tempfile::NamedTempFile {
        let mut f = tempfile::NamedTempFile::new().unwrap();
        f.write_all(text.as_bytes()).unwrap();
        f
    }

    #[test]
    fn reads_fmpy_style_files_with_jumps_and_booleans() {
        let f = file("\"time\",\"u\",b\n0,1.5,false\n1,1.5,false\n1,-2e-3,true\n");
        let input = InputFile::read(f.path()).unwrap();
        assert_eq!(input.names, ["u", "b"]);
        assert_eq!(input.times, [0.0, 1.0, 1.0]);
        assert_eq!(input.columns, [vec![1.5, 1.5, -2e-3], vec![0.0, 0.0, 1.0]]);
        assert_eq!(input.units, [None, None]);
        assert_eq!(&input.lines[..], [2, 3, 4]);
    }

    #[test]
    fn a_header_gives_a_column_its_unit_in_brackets() {
        let f = file("time,psi_ref [deg],\"plant.u1[MU]\",k [ ]\n0,-20,0.5,1\n15,10,0.5,1\n");
        let input = InputFile::read(f.path()).unwrap();
        assert_eq!(input.names, ["psi_ref", "plant.u1", "k"]);
        assert_eq!(
            input.units,
            [
                Some("deg".to_string()),
                Some("MU".to_string()),
                Some(String::new())
            ]
        );
        assert_eq!(&input.lines[..], [2, 3]);
        for (header, want) in [
            (
                "u [deg",
                "'u [deg' is not a name followed by its unit in brackets",
            ),
            ("u deg]", "'u deg]' has a ']' without a '['"),
            ("[deg]", "'[deg]' is not a name followed by its unit"),
            ("u [a][b]", "'u [a][b]' is not a name followed by its unit"),
            ("u,u [deg]", "two columns are named 'u'"),
        ] {
            let f = file(&format!("time,{header}\n0,1,1\n"));
            let err = InputFile::read(f.path()).unwrap_err();
            assert!(
                err.contains(want) && err.contains("line 1"),
                "{header}: {err}"
            );
        }
    }

    #[test]
    fn every_problem_names_the_file_line_and_column() {
        let cases = [
            (
                "t,u\n0,1\n",
                "line 1: the first column must be 'time', not 't'",
            ),
            ("time\n0\n", "line 1: no column after 'time'"),
            ("time,u,u\n0,1,2\n", "two columns are named 'u'"),
            (
                "time,u\n0,1\n1,x\n",
                "line 3, column 'u': 'x' is not a finite number",
            ),
            (
                "time,u\n0,1\n1,inf\n",
                "line 3, column 'u': 'inf' is not a finite number",
            ),
            (
                "time,u\n0,1\n1\n",
                "line 3: 1 fields, but the header names 2",
            ),
            (
                "time,u\n1,1\n0.5,2\n",
                "line 3: time 0.5 is before the previous row's 1",
            ),
            ("time,u\n", "no rows after the header"),
        ];
        for (text, want) in cases {
            let f = file(text);
            let err = InputFile::read(f.path()).unwrap_err();
            assert!(
                err.contains(&f.path().display().to_string()) && err.contains(want),
                "{text:?}: {err}"
            );
        }
    }
}
