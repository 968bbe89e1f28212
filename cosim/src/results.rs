//! Recorded results: an in-memory trace for metrics and plots, and an incremental CSV
//! file in FMPy's result conventions (first column `time`, quoted variable names, one row per
//! communication point, and in Model Exchange one just before and one just after each event;
//! Integers written `3`, Booleans `True`/`False`, as `fmpy.util.write_csv` writes them).

use std::fs::File;
use std::io::{self, Seek, Write};
use std::path::{Path, PathBuf};

/// Column-major samples of named signals; column 0 is `time`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Trace {
    /// An empty trace with `time` followed by `names`.
    pub fn new(names: &[String]) -> Trace {
        let mut all = vec!["time".to_string()];
        all.extend(names.iter().cloned());
        let columns = vec![Vec::new(); all.len()];
        Trace {
            names: all,
            columns,
        }
    }

    /// Column names, `time` first.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// True without rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The samples of one column.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// The time column.
    pub fn time(&self) -> &[f64] {
        &self.columns[0]
    }

    /// Appends one row (`time` first); a row of the wrong width is an error.
    pub fn push(&mut self, row: &[f64]) -> io::Result<()> {
        if row.len() != self.columns.len() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "row has {} values for {} columns",
                    row.len(),
                    self.columns.len()
                ),
            ));
        }
        for (c, v) in self.columns.iter_mut().zip(row) {
            c.push(*v);
        }
        Ok(())
    }
}

/// How a numeric column is written: FMPy's `write_csv` writes each value with Python's
/// `str()` of its NumPy type, so an Integer (and an Enumeration, which FMPy records as an
/// Integer) is `3` and a Boolean `True`/`False`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CellFormat {
    /// The shortest decimal that reads back to the same bits.
    #[default]
    Real,
    /// A whole number, `-3` (a value that is not one, which the master does not record in an
    /// Integer column, is written as a Real).
    Integer,
    /// `True` for any value but zero, else `False`.
    Boolean,
}

/// Writes rows to a CSV file as they come; every row is complete on disk after `flush`. A
/// failed write (a full disk) leaves whole rows only, and its error says how many reached the
/// file.
pub struct CsvWriter {
    path: PathBuf,
    out: File,
    width: usize,
    /// How each numeric column (`time` first) is written.
    formats: Vec<CellFormat>,
    /// Text (String variable) columns after the numbers.
    text_width: usize,
    /// Formatted rows not yet written, and how many.
    pending: Vec<u8>,
    pending_rows: u64,
    /// Rows and bytes (the header included) in the file.
    rows_on_disk: u64,
    bytes_on_disk: u64,
    line: String,
    digits: zmij::Buffer,
}

/// Bytes gathered before a write to the file.
const WRITE_CHUNK: usize = 64 * 1024;

/// Quotes a header name as FMPy does, and a String cell, doubling embedded quotes: Python's
/// `csv` module reads such a field back whole, commas, quotes and line breaks included.
fn quote(name: &str) -> String {
    format!("\"{}\"", name.replace('"', "\"\""))
}

impl CsvWriter {
    /// Creates `path` and writes the header `"time","a","b",…`.
    pub fn create(path: &Path, names: &[String]) -> io::Result<CsvWriter> {
        CsvWriter::create_with_text(path, names, &[])
    }

    /// As [`CsvWriter::create`], with text columns `text_names` after the numbers.
    pub fn create_with_text(
        path: &Path,
        names: &[String],
        text_names: &[String],
    ) -> io::Result<CsvWriter> {
        let file = File::create(path).map_err(|e| {
            io::Error::new(e.kind(), format!("cannot create {}: {e}", path.display()))
        })?;
        let header: Vec<String> = std::iter::once("time")
            .chain(names.iter().map(String::as_str))
            .chain(text_names.iter().map(String::as_str))
            .map(quote)
            .collect();
        let mut w = CsvWriter {
            path: path.to_path_buf(),
            out: file,
            width: names.len() + 1,
            formats: vec![CellFormat::Real; names.len() + 1],
            text_width: text_names.len(),
            pending: Vec::with_capacity(2 * WRITE_CHUNK),
            pending_rows: 0,
            rows_on_disk: 0,
            bytes_on_disk: 0,
            line: String::new(),
            digits: zmij::Buffer::new(),
        };
        w.pending.extend_from_slice(header.join(",").as_bytes());
        w.pending.push(b'\n');
        w.flush()?;
        Ok(w)
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// How the numeric columns after `time` are written (one format each; every column is a
    /// Real until this is called).
    pub fn set_formats(&mut self, formats: &[CellFormat]) -> io::Result<()> {
        if formats.len() + 1 != self.width {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "{} formats for {} columns of {}",
                    formats.len(),
                    self.width - 1,
                    self.path.display()
                ),
            ));
        }
        self.formats.truncate(1);
        self.formats.extend_from_slice(formats);
        Ok(())
    }

    /// Appends one row (`time` first). Numbers are written in the shortest form that reads back
    /// to the same bits, with an exponent where that is shorter (`2.2e-308`, not 310 digits).
    pub fn write_row(&mut self, row: &[f64]) -> io::Result<()> {
        self.write_row_with_text(row, &[])
    }

    /// Appends one row with its text cells (quoted, quotes doubled) after the numbers.
    pub fn write_row_with_text(&mut self, row: &[f64], texts: &[String]) -> io::Result<()> {
        if texts.len() != self.text_width {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "row has {} texts for {} text columns of {}",
                    texts.len(),
                    self.text_width,
                    self.path.display()
                ),
            ));
        }
        if row.len() != self.width {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "row has {} values for {} columns of {}",
                    row.len(),
                    self.width,
                    self.path.display()
                ),
            ));
        }
        // One line formatted in a reused buffer, then one write: cheaper than a
        // formatted write per value through the io adapter.
        self.line.clear();
        for (i, (v, f)) in row.iter().zip(&self.formats).enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            match f {
                CellFormat::Boolean => self.line.push_str(if *v != 0.0 { "True" } else { "False" }),
                // Integer values are exact in an f64 up to 2^53; i32 and i64 ones alike.
                CellFormat::Integer if v.fract() == 0.0 && v.abs() < 9.0e15 => {
                    use std::fmt::Write as _;
                    let _ = write!(self.line, "{}", *v as i64);
                }
                _ => self.line.push_str(self.digits.format(*v)),
            }
        }
        for t in texts {
            self.line.push(',');
            self.line.push_str(&quote(t));
        }
        self.line.push('\n');
        self.pending.extend_from_slice(self.line.as_bytes());
        self.pending_rows += 1;
        if self.pending.len() >= WRITE_CHUNK {
            self.flush()?;
        }
        Ok(())
    }

    /// Rows in the file so far.
    pub fn rows_on_disk(&self) -> u64 {
        self.rows_on_disk
    }

    /// Pushes the pending rows to the file. On failure the file is cut back to its last whole
    /// row (where the file allows) and the error names the file and what it holds.
    pub fn flush(&mut self) -> io::Result<()> {
        if self.pending.is_empty() {
            return Ok(());
        }
        match self.out.write_all(&self.pending) {
            Ok(()) => {
                self.bytes_on_disk += self.pending.len() as u64;
                self.rows_on_disk += self.pending_rows;
                self.pending.clear();
                self.pending_rows = 0;
                Ok(())
            }
            Err(e) => {
                // A partial write may have left half a row: cut it off (not possible on
                // every file, e.g. a device; the count below is then still right).
                let _ = self.out.set_len(self.bytes_on_disk);
                let _ = self.out.seek(io::SeekFrom::Start(self.bytes_on_disk));
                let lost = self.pending_rows;
                self.pending.clear();
                self.pending_rows = 0;
                let held = if self.bytes_on_disk == 0 {
                    "nothing was written".to_string()
                } else {
                    format!(
                        "it holds the header and {} whole row(s); the {lost} after them are \
                         not written (the figures of metrics.json include them)",
                        self.rows_on_disk
                    )
                };
                Err(io::Error::new(
                    e.kind(),
                    format!("cannot write {}: {e}; {held}", self.path.display()),
                ))
            }
        }
    }
}

/// Which row of a communication point an event row repeats: the values before an event on
/// the communication point that starts a step are that point's row, the values after one on
/// the point that ends it the next row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Repeats {
    /// A row of its own (an event inside the step).
    Nothing,
    /// The row recorded last.
    Previous,
    /// The row recorded next.
    Next,
}

/// A callback that sees each recorded row.
type RowObserver = Box<dyn FnMut(&[f64])>;

/// Where the master sends each recorded row: memory, and a CSV file when one is open.
pub struct ResultSink {
    /// Every row, or with [`ResultSink::keep_envelope`] the envelope's rows.
    pub trace: Trace,
    envelope: Option<Envelope>,
    pub csv: Option<CsvWriter>,
    /// Flush the CSV file after every row.
    pub flush_each_row: bool,
    rows: u64,
    /// The row's positions the CSV file holds (`time` first), when it holds a selection.
    csv_columns: Option<Vec<usize>>,
    csv_row: Vec<f64>,
    /// Rows go to the CSV file only from each multiple of the output interval on.
    interval: Option<OutputInterval>,
    /// The last row when it was not written (the file always ends with the last row).
    unwritten: Option<(Vec<f64>, Vec<String>)>,
    /// The current values of the file's text columns, set before each row.
    pub texts: Vec<String>,
    /// See every row as it is recorded (`time` first): figures computed as the rows come, a
    /// stream, a check.
    observers: Vec<RowObserver>,
    /// Rows go to `trace` (or its envelope); see [`ResultSink::keep_no_rows`].
    keep_rows: bool,
    /// Whether the file took the row recorded last (an output interval may leave it out).
    last_written: bool,
}

/// Which rows the CSV file takes: the first at or after each t0 + k·dt.
#[derive(Debug, Clone, Copy)]
struct OutputInterval {
    t0: f64,
    dt: f64,
    next: u64,
}

impl OutputInterval {
    /// Whether the row of `t` would be due.
    fn peek(mut self, t: f64) -> bool {
        self.due(t)
    }

    /// Whether the row of `t` is due, and if so the next one's index.
    fn due(&mut self, t: f64) -> bool {
        // Communication points are t0 + i·h, computed without accumulation; a little slack
        // keeps a point that lands on a multiple from falling just short of it.
        let k = (t - self.t0) / self.dt;
        if k + 1e-9 < self.next as f64 {
            return false;
        }
        self.next = (k + 1e-9).floor() as u64 + 1;
        true
    }
}

impl ResultSink {
    /// Memory only.
    pub fn in_memory(names: &[String]) -> ResultSink {
        ResultSink {
            trace: Trace::new(names),
            envelope: None,
            csv: None,
            flush_each_row: false,
            rows: 0,
            csv_columns: None,
            csv_row: Vec::new(),
            interval: None,
            unwritten: None,
            texts: Vec::new(),
            observers: Vec::new(),
            keep_rows: true,
            last_written: true,
        }
    }

    /// Calls `f` with every row as it is recorded (`time` first, then the columns), after
    /// the observers added before it.
    pub fn observe(&mut self, f: impl FnMut(&[f64]) + 'static) {
        self.observers.push(Box::new(f));
    }

    /// Memory and `path`.
    pub fn with_csv(names: &[String], path: &Path) -> io::Result<ResultSink> {
        ResultSink::with_csv_columns(names, path, None, &[])
    }

    /// Memory, and in `path` only the columns `selection` (indices into `names`): the figures
    /// and metrics still see every column.
    pub fn with_csv_selection(
        names: &[String],
        path: &Path,
        selection: &[usize],
    ) -> io::Result<ResultSink> {
        ResultSink::with_csv_columns(names, path, Some(selection), &[])
    }

    /// Memory and `path`: the numeric columns of `selection` (all without one), then the text
    /// columns `text_names` (String variables, from [`ResultSink::texts`]), which only the file
    /// holds.
    pub fn with_csv_columns(
        names: &[String],
        path: &Path,
        selection: Option<&[usize]>,
        text_names: &[String],
    ) -> io::Result<ResultSink> {
        let mut sink = ResultSink::in_memory(names);
        let chosen: Vec<String> = match selection {
            Some(sel) => sel.iter().map(|&i| names[i].clone()).collect(),
            None => names.to_vec(),
        };
        sink.csv = Some(CsvWriter::create_with_text(path, &chosen, text_names)?);
        sink.csv_columns = selection.map(|sel| {
            std::iter::once(0)
                .chain(sel.iter().map(|i| i + 1))
                .collect()
        });
        sink.texts = vec![String::new(); text_names.len()];
        Ok(sink)
    }

    /// How each column of `names` (as given to the constructor, `time` excluded) is written
    /// to the CSV file; columns the file leaves out are skipped. Without a file, nothing.
    pub fn set_column_formats(&mut self, formats: &[CellFormat]) -> io::Result<()> {
        let Some(csv) = &mut self.csv else {
            return Ok(());
        };
        if formats.len() + 1 != self.trace.names().len() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "{} formats for {} columns",
                    formats.len(),
                    self.trace.names().len() - 1
                ),
            ));
        }
        match &self.csv_columns {
            Some(cols) => {
                let chosen: Vec<CellFormat> = cols[1..].iter().map(|&i| formats[i - 1]).collect();
                csv.set_formats(&chosen)
            }
            None => csv.set_formats(formats),
        }
    }

    /// Writes to the CSV file only the first row at or after each `t0 + k·dt`, and the last
    /// row (the metrics and figures still see every row).
    pub fn set_output_interval(&mut self, t0: f64, dt: f64) {
        self.interval = Some(OutputInterval { t0, dt, next: 0 });
    }

    /// Keeps, instead of every row, the rows where some column reaches its least or greatest
    /// value within each of `buckets` equal slices of [t0, t_end] (and the first and last
    /// row): every extreme of every column, as real rows, in memory independent of the run's
    /// length. What the figures need; the CSV and the metrics still see every row.
    /// `differences` are column pairs (y, r) whose difference y − r is plotted too (a tracking
    /// error): the rows of its extremes are kept as well.
    pub fn keep_envelope(
        &mut self,
        t0: f64,
        t_end: f64,
        buckets: usize,
        differences: Vec<(usize, usize)>,
    ) {
        self.envelope = Some(Envelope::new(
            t0,
            t_end,
            buckets,
            self.trace.names().len(),
            differences,
        ));
    }

    /// Keeps no row in memory (the observers, the CSV file and the row count still see every
    /// one): for runs scored by an observer alone, such as the runs of a sweep.
    pub fn keep_no_rows(&mut self) {
        self.envelope = None;
        self.keep_rows = false;
    }

    /// Rows recorded.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Records one row.
    pub fn record(&mut self, row: &[f64]) -> io::Result<()> {
        if row.len() != self.trace.names().len() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "row has {} values for {} columns",
                    row.len(),
                    self.trace.names().len()
                ),
            ));
        }
        self.rows += 1;
        match &mut self.envelope {
            Some(env) => env.add(row, &mut self.trace)?,
            None if self.keep_rows => self.trace.push(row)?,
            None => {}
        }
        for f in &mut self.observers {
            f(row);
        }
        if self.csv.is_none() {
            return Ok(());
        }
        self.last_written = true;
        if let Some(interval) = &mut self.interval
            && !interval.due(row[0])
        {
            self.last_written = false;
            match &mut self.unwritten {
                Some((held, texts)) => {
                    held.clear();
                    held.extend_from_slice(row);
                    texts.clone_from(&self.texts);
                }
                None => self.unwritten = Some((row.to_vec(), self.texts.clone())),
            }
            return Ok(());
        }
        if let Some((held, _)) = &mut self.unwritten {
            held.clear();
        }
        let texts = std::mem::take(&mut self.texts);
        let written = self.write_csv(row, &texts);
        self.texts = texts;
        written
    }

    /// Records a row just before or just after an event inside a step (Model Exchange), at
    /// the event's time: into the trace and the CSV file, whatever the output interval (FMPy
    /// records every event), but not to the observers, whose figures (the metrics) stay those
    /// of the communication points. A row that `repeats` the communication point's row of the
    /// same time (an event on a communication point) goes to the file only when that row does
    /// not (an output interval left it out). Returns whether it was a row of its own.
    pub fn record_event(
        &mut self,
        row: &[f64],
        texts: &[String],
        repeats: Repeats,
    ) -> io::Result<bool> {
        if row.len() != self.trace.names().len() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "row has {} values for {} columns",
                    row.len(),
                    self.trace.names().len()
                ),
            ));
        }
        let own = repeats == Repeats::Nothing;
        if own {
            self.rows += 1;
            match &mut self.envelope {
                Some(env) => env.add(row, &mut self.trace)?,
                None if self.keep_rows => self.trace.push(row)?,
                None => {}
            }
        }
        let in_file = match repeats {
            Repeats::Nothing => true,
            Repeats::Previous => !self.last_written,
            Repeats::Next => self.interval.is_some_and(|i| !i.peek(row[0])),
        };
        if in_file && self.csv.is_some() {
            // A row held back as possibly the last one is not the last any more.
            if let Some((held, _)) = &mut self.unwritten {
                held.clear();
            }
            self.write_csv(row, texts)?;
        }
        Ok(own)
    }

    /// Whether rows at events would be kept anywhere (the trace or a file).
    pub fn takes_event_rows(&self) -> bool {
        self.keep_rows || self.csv.is_some()
    }

    fn write_csv(&mut self, row: &[f64], texts: &[String]) -> io::Result<()> {
        let Some(csv) = &mut self.csv else {
            return Ok(());
        };
        match &self.csv_columns {
            Some(cols) => {
                self.csv_row.clear();
                self.csv_row.extend(cols.iter().map(|&i| row[i]));
                csv.write_row_with_text(&self.csv_row, texts)?;
            }
            None => csv.write_row_with_text(row, texts)?,
        }
        if self.flush_each_row {
            csv.flush()?;
        }
        Ok(())
    }

    /// Flushes the CSV file, if any, and the envelope's last slice into the trace.
    pub fn flush(&mut self) -> io::Result<()> {
        if let Some(env) = &mut self.envelope {
            env.flush(&mut self.trace)?;
        }
        if let Some((last, texts)) = self.unwritten.take().filter(|(r, _)| !r.is_empty()) {
            self.write_csv(&last, &texts)?;
        }
        match &mut self.csv {
            Some(csv) => csv.flush(),
            None => Ok(()),
        }
    }
}

/// The extreme rows of each time slice (see [`ResultSink::keep_envelope`]).
#[derive(Debug, Clone)]
struct Envelope {
    t0: f64,
    width: f64,
    slice: Option<i64>,
    /// The tracked quantities: each column (time excluded), then each difference.
    differences: Vec<(usize, usize)>,
    /// The rows of the current slice, one after the other (a slice holds a bounded number).
    rows: Vec<f64>,
    row_len: usize,
    /// Per tracked quantity: its least and greatest value in the slice, and the row (in
    /// `rows`) where it first took it.
    least: Vec<Option<(f64, usize)>>,
    greatest: Vec<Option<(f64, usize)>>,
    /// The newest row of the slices emitted, kept for the end of the run.
    last: Vec<f64>,
    first_done: bool,
}

impl Envelope {
    fn new(
        t0: f64,
        t_end: f64,
        buckets: usize,
        width: usize,
        differences: Vec<(usize, usize)>,
    ) -> Envelope {
        let span = (t_end - t0).max(f64::MIN_POSITIVE);
        let tracked = width.saturating_sub(1) + differences.len();
        Envelope {
            t0,
            width: span / buckets.max(1) as f64,
            slice: None,
            differences,
            rows: Vec::new(),
            row_len: width,
            least: vec![None; tracked],
            greatest: vec![None; tracked],
            last: Vec::new(),
            first_done: false,
        }
    }

    fn add(&mut self, row: &[f64], trace: &mut Trace) -> io::Result<()> {
        if !self.first_done {
            self.first_done = true;
            trace.push(row)?;
        }
        let slice = ((row[0] - self.t0) / self.width).floor() as i64;
        if self.slice != Some(slice) {
            self.emit(trace)?;
            self.slice = Some(slice);
        }
        // Only the slice's rows are copied (once each); the extremes are kept as positions.
        self.row_len = row.len();
        let k = self.rows.len() / self.row_len.max(1);
        self.rows.extend_from_slice(row);
        let columns = row.len() - 1;
        for q in 0..self.least.len() {
            let v = match q.checked_sub(columns) {
                None => row[q + 1],
                Some(d) => {
                    let (y, rf) = self.differences[d];
                    row[y] - row[rf]
                }
            };
            if self.least[q].is_none_or(|(m, _)| v < m) {
                self.least[q] = Some((v, k));
            }
            if self.greatest[q].is_none_or(|(m, _)| v > m) {
                self.greatest[q] = Some((v, k));
            }
        }
        Ok(())
    }

    /// Moves the slice's extreme rows into the trace, in time order, each once.
    fn emit(&mut self, trace: &mut Trace) -> io::Result<()> {
        let n = self.row_len.max(1);
        if self.rows.len() >= n {
            self.last.clear();
            self.last
                .extend_from_slice(&self.rows[self.rows.len() - n..]);
        }
        let mut picked: Vec<usize> = self
            .least
            .iter()
            .chain(&self.greatest)
            .filter_map(|e| e.map(|(_, k)| k))
            .collect();
        picked.sort_unstable();
        picked.dedup();
        let last_t = trace.time().last().copied();
        for k in picked {
            let r = &self.rows[k * n..(k + 1) * n];
            if Some(r[0]) != last_t {
                trace.push(r)?;
            }
        }
        self.rows.clear();
        self.least.iter_mut().for_each(|e| *e = None);
        self.greatest.iter_mut().for_each(|e| *e = None);
        Ok(())
    }

    /// The last slice and the run's last row.
    fn flush(&mut self, trace: &mut Trace) -> io::Result<()> {
        self.emit(trace)?;
        if !self.last.is_empty() && trace.time().last() != Some(&self.last[0]) {
            trace.push(&self.last)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal reader for the written format: quoted header, plain numbers.
    fn parse(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
        let mut lines = text.lines();
        let header = lines
            .next()
            .unwrap()
            .split(',')
            .map(|h| {
                assert!(
                    h.starts_with('"') && h.ends_with('"'),
                    "unquoted header {h}"
                );
                h[1..h.len() - 1].to_string()
            })
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
            .collect();
        (header, rows)
    }

    #[test]
    fn csv_round_trips_and_is_flushed_row_by_row() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.csv");
        let names = vec!["plant.psi".to_string(), "psi_ref".to_string()];
        let mut sink = ResultSink::with_csv(&names, &path).unwrap();
        let rows = [
            [0.0, -std::f64::consts::FRAC_PI_4, 0.1],
            [0.001, 1e-300, -2.5],
            [0.002, 12345.678, 0.0],
        ];
        for r in &rows {
            sink.record(r).unwrap();
        }
        sink.flush().unwrap();
        // Read while the writer is still open: flushed rows are on disk.
        let (header, parsed) = parse(&std::fs::read_to_string(&path).unwrap());
        assert_eq!(header, vec!["time", "plant.psi", "psi_ref"]);
        assert_eq!(parsed.len(), 3);
        for (p, r) in parsed.iter().zip(&rows) {
            assert_eq!(p.as_slice(), r.as_slice(), "values round-trip exactly");
        }
        assert_eq!(sink.trace.column("psi_ref").unwrap(), &[0.1, -2.5, 0.0]);
        assert_eq!(sink.trace.time(), &[0.0, 0.001, 0.002]);
        assert!(sink.record(&[1.0]).is_err(), "short row rejected");
    }

    #[test]
    fn numbers_are_short_with_exponents_and_read_back_bit_for_bit() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.csv");
        let names = vec!["x".to_string()];
        let mut csv = CsvWriter::create(&path, &names).unwrap();
        // Extremes of the range, a subnormal, negative zero and a spread of arbitrary bit
        // patterns (a fixed xorshift sequence, so the test is reproducible).
        let mut values = vec![
            2.2e-308,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -f64::MAX,
            -0.0,
            0.1,
            1e21,
            123456789.0,
        ];
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        while values.len() < 2000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let v = f64::from_bits(state);
            if v.is_finite() {
                values.push(v);
            }
        }
        for (i, v) in values.iter().enumerate() {
            csv.write_row(&[i as f64, *v]).unwrap();
        }
        csv.flush().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut longest = 0;
        for (line, want) in text.lines().skip(1).zip(&values) {
            let field = line.split(',').nth(1).unwrap();
            let back: f64 = field.parse().unwrap();
            assert_eq!(
                back.to_bits(),
                want.to_bits(),
                "{field} reads back as {back}"
            );
            longest = longest.max(field.len());
        }
        // 17 significant digits, sign, point, 'e', sign and 3 exponent digits at most.
        assert!(longest <= 24, "a field of {longest} characters");
        let first = text.lines().nth(1).unwrap();
        assert_eq!(first, "0.0,2.2e-308", "shortest form with an exponent");
    }

    #[test]
    fn with_flush_each_row_every_row_is_on_disk_at_once() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.csv");
        let names = vec!["x".to_string()];
        let lines = |p: &Path| std::fs::read_to_string(p).unwrap().lines().count();
        let mut sink = ResultSink::with_csv(&names, &path).unwrap();
        sink.flush_each_row = true;
        sink.record(&[0.0, 1.0]).unwrap();
        assert_eq!(lines(&path), 2, "header and the row, without a flush");
        sink.record(&[0.1, 2.0]).unwrap();
        assert_eq!(lines(&path), 3);
        // Without it, rows wait in the buffer (a killed process would lose them); the header
        // is written at once, so an unwritable file is known before the run.
        let buffered = dir.path().join("buffered.csv");
        let mut sink = ResultSink::with_csv(&names, &buffered).unwrap();
        assert_eq!(lines(&buffered), 1);
        sink.record(&[0.0, 1.0]).unwrap();
        assert_eq!(lines(&buffered), 1, "the row waits in the buffer");
        sink.flush().unwrap();
        assert_eq!(lines(&buffered), 2);
        assert_eq!(sink.csv.as_ref().unwrap().rows_on_disk(), 1);
    }

    #[test]
    fn the_envelope_keeps_every_extreme_as_real_rows_in_bounded_memory() {
        // 100 000 rows of two columns over 10 s: a slow sine, and a spike of one row.
        let names = vec!["a".to_string(), "b".to_string()];
        let mut sink = ResultSink::in_memory(&names);
        sink.keep_envelope(0.0, 10.0, 20, vec![(1, 2)]);
        let row = |i: usize| {
            let t = i as f64 * 1e-4;
            let b = if i == 54_321 { 7.0 } else { 0.0 };
            [t, (t * 0.7).sin(), b]
        };
        for i in 0..=100_000 {
            sink.record(&row(i)).unwrap();
        }
        sink.flush().unwrap();
        let tr = &sink.trace;
        // At most the least and greatest row of each column and of a − b per slice, plus the
        // first and last.
        assert!(tr.len() <= 20 * 6 + 2, "{} rows", tr.len());
        let t = tr.time();
        assert!(t.windows(2).all(|w| w[0] < w[1]), "time order, no repeats");
        assert_eq!(
            (t[0], *t.last().unwrap()),
            (0.0, 10.0),
            "first and last row"
        );
        // Every kept row is a recorded one, and the extremes are among them.
        for (k, &tk) in t.iter().enumerate() {
            let i = (tk / 1e-4).round() as usize;
            assert_eq!(tr.column("a").unwrap()[k], row(i)[1]);
            assert_eq!(tr.column("b").unwrap()[k], row(i)[2]);
        }
        let b = tr.column("b").unwrap();
        assert_eq!(
            b.iter().copied().fold(f64::MIN, f64::max),
            7.0,
            "the one-row spike"
        );
        let a = tr.column("a").unwrap();
        let max_a = (0..=100_000).map(|i| row(i)[1]).fold(f64::MIN, f64::max);
        assert_eq!(a.iter().copied().fold(f64::MIN, f64::max), max_a);
        assert_eq!(sink.rows(), 100_001);
        // The difference a − b has its extremes among the kept rows too.
        let diff: Vec<f64> = a.iter().zip(b).map(|(a, b)| a - b).collect();
        let min_diff = (0..=100_000)
            .map(|i| row(i)[1] - row(i)[2])
            .fold(f64::MAX, f64::min);
        assert_eq!(diff.iter().copied().fold(f64::MAX, f64::min), min_diff);
    }

    #[test]
    fn header_quotes_are_escaped() {
        assert_eq!(quote("a\"b"), "\"a\"\"b\"");
    }

    #[test]
    fn create_in_missing_directory_names_the_file() {
        let err = CsvWriter::create(Path::new("/nonexistent-dir/x/results.csv"), &[])
            .err()
            .unwrap();
        assert!(err.to_string().contains("/nonexistent-dir/x/results.csv"));
    }

    #[test]
    fn a_selection_and_an_output_interval_thin_the_file_but_not_the_memory() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.csv");
        let names = ["a".to_string(), "b".to_string(), "c".to_string()];
        let mut sink = ResultSink::with_csv_selection(&names, &path, &[2, 0]).unwrap();
        sink.set_output_interval(0.0, 0.3);
        // Communication points of h = 0.1 up to 1.05 (a shorter last step).
        let times: Vec<f64> = (0..=10).map(|i| i as f64 * 0.1).chain([1.05]).collect();
        for &t in &times {
            sink.record(&[t, 10.0 * t, 20.0 * t, 30.0 * t]).unwrap();
        }
        sink.flush().unwrap();
        let (header, rows) = parse(&std::fs::read_to_string(&path).unwrap());
        assert_eq!(header, ["time", "c", "a"]);
        let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
        // 0, 0.3, 0.6, 0.9 (each on its multiple, whatever the rounding of i·0.1), and the
        // last row.
        assert_eq!(t, [times[0], times[3], times[6], times[9], 1.05]);
        for r in &rows {
            assert_eq!((r[1], r[2]), (30.0 * r[0], 10.0 * r[0]));
        }
        assert_eq!(sink.rows(), 12);
        assert_eq!(sink.trace.len(), 12);
    }

    /// Event rows go to the file whatever the output interval, but not to the observers; one
    /// that repeats a communication point's row goes to the file only when that row does not.
    #[test]
    fn event_rows_fill_the_file_and_the_trace_but_not_the_observers() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.csv");
        let names = ["n".to_string(), "on".to_string()];
        let mut sink = ResultSink::with_csv(&names, &path).unwrap();
        sink.set_column_formats(&[CellFormat::Integer, CellFormat::Boolean])
            .unwrap();
        sink.set_output_interval(0.0, 0.2);
        let seen = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
        let tap = std::rc::Rc::clone(&seen);
        sink.observe(move |row| tap.borrow_mut().push(row[0]));
        sink.record(&[0.0, 0.0, 0.0]).unwrap();
        // Steps of 0.1 s: an event inside the first (n 0 → 1) and one on its end (n 1 → 2, the
        // point's row left out by the interval), then one on the end of the second (on
        // false → true, the point's row written).
        assert!(
            sink.record_event(&[0.05, 0.0, 0.0], &[], Repeats::Nothing)
                .unwrap()
        );
        assert!(
            sink.record_event(&[0.05, 1.0, 0.0], &[], Repeats::Nothing)
                .unwrap()
        );
        assert!(
            sink.record_event(&[0.1, 1.0, 0.0], &[], Repeats::Nothing)
                .unwrap()
        );
        assert!(
            !sink
                .record_event(&[0.1, 2.0, 0.0], &[], Repeats::Next)
                .unwrap()
        );
        sink.record(&[0.1, 2.0, 0.0]).unwrap();
        assert!(
            sink.record_event(&[0.2, 2.0, 0.0], &[], Repeats::Nothing)
                .unwrap()
        );
        assert!(
            !sink
                .record_event(&[0.2, 2.0, 1.0], &[], Repeats::Next)
                .unwrap()
        );
        sink.record(&[0.2, 2.0, 1.0]).unwrap();
        sink.flush().unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "\"time\",\"n\",\"on\"\n0.0,0,False\n0.05,0,False\n0.05,1,False\n0.1,1,False\n\
             0.1,2,False\n0.2,2,False\n0.2,2,True\n"
        );
        assert_eq!(*seen.borrow(), [0.0, 0.1, 0.2], "communication points only");
        assert_eq!(sink.trace.time(), [0.0, 0.05, 0.05, 0.1, 0.1, 0.2, 0.2]);
        assert_eq!(sink.rows(), 7);
    }
}
