//! The live view, the board's rows and the progress line as one hook of the experiment's run.

use crate::LiveOptions;
use crate::link::SampleTap;
use crate::server::{Ending, LiveServer};
use crate::terminal::ProgressLine;
use anyhow::{Result, bail};
use cosim::results::ResultSink;
use cosim::system::System;
use experiment::config::Config;
use experiment::run::{Built, RunEnd, RunHook};
use std::path::{Path, PathBuf};

/// What watches a run: with `live`, the page (which feeds the board its rows); else, when a
/// progress line or a caller's board wants them, the board's rows alone; and the progress
/// line on standard error.
#[derive(Default)]
pub struct Watch {
    /// Serve the live view (`--live`).
    pub live: Option<LiveOptions>,
    /// Draw the progress line of a wall-clock run on standard error.
    pub progress_line: bool,
    /// Feed the board the axes' errors of each row even without a progress line (a caller
    /// reads the board: HIL's adapter).
    pub board_rows: bool,
    /// The real-time loop's CPU (`hil --cpu`): the helper threads stay off it.
    pub loop_cpu: Option<usize>,
    tap: Option<SampleTap>,
    server: Option<LiveServer>,
    line: Option<ProgressLine>,
}

impl Watch {
    /// A watch of these parts.
    pub fn new(
        live: Option<LiveOptions>,
        progress_line: bool,
        board_rows: bool,
        loop_cpu: Option<usize>,
    ) -> Watch {
        Watch {
            live,
            progress_line,
            board_rows,
            loop_cpu,
            ..Watch::default()
        }
    }
}

/// The axes' (output, reference) row indices (time at 0) among `columns`.
fn axis_columns(cfg: &Config, columns: &[String]) -> Vec<(usize, usize)> {
    let col = |n: &str| columns.iter().position(|c| c == n);
    cfg.axes
        .iter()
        .filter_map(|a| Some((col(&a.output)? + 1, col(&a.reference)? + 1)))
        .collect()
}

impl RunHook for Watch {
    fn columns(&self, cfg: &Config) -> Vec<String> {
        // The live view's plots are recorded too when it is on, and the sources, whose values
        // in force the page's reference fields show.
        match self.live {
            Some(_) => cfg
                .live
                .iter()
                .flat_map(|p| p.columns.iter().cloned())
                .chain(cfg.signals.iter().map(|s| s.name.clone()))
                .collect(),
            None => Vec::new(),
        }
    }

    fn built(&mut self, run: &Built<'_>, system: &mut System) -> Result<()> {
        // The page from the system as built, its changes through the master's steering (each
        // in the change column, which must exist before the file does).
        let Some(lo) = &self.live else {
            return Ok(());
        };
        if run.opts.output_interval.is_some() {
            bail!(
                "--live logs each change in the row after it, which --output-interval may \
                 leave out of results.csv: use one or the other"
            );
        }
        let spec = crate::spec::build(
            run.cfg,
            run.units,
            system.column_names(),
            lo.about.clone(),
            run.step,
            run.stop,
        )?;
        let axes = axis_columns(run.cfg, system.column_names());
        let (loop_end, server_end) =
            crate::link::channel(spec.row_indices(), axes, run.board.clone());
        system.set_steering(Box::new(loop_end.steering));
        system.add_change_column(crate::CHANGE_COLUMN);
        // Bound before the output directory is touched: an address that cannot be served
        // leaves an earlier run's files as they were.
        let listener = crate::server::bind(&lo.addr)?;
        let server = crate::server::start(
            listener,
            lo.access.clone(),
            spec,
            server_end,
            run.board.clone(),
            self.loop_cpu,
        )?;
        self.tap = Some(loop_end.tap);
        self.server = Some(server);
        Ok(())
    }

    fn observe(&mut self, run: &Built<'_>, columns: &[String], sink: &mut ResultSink) {
        match (self.tap.take(), &self.server) {
            (Some(mut tap), Some(server)) => {
                sink.observe(move |row| tap.row(row));
                // The token is the run's secret: it goes to the operator's terminal only.
                eprintln!("live view: {}", server.url());
            }
            _ if self.progress_line || self.board_rows => {
                let board = run.board.clone();
                let axes = axis_columns(run.cfg, columns);
                let mut errors = Vec::new();
                sink.observe(move |row| {
                    errors.clear();
                    errors.extend(axes.iter().map(|&(y, r)| row[y] - row[r]));
                    board.row(row[0], &errors);
                });
            }
            _ => {}
        }
        if self.progress_line {
            // The axes the board's errors are of (those whose columns the run has), in order.
            let has = |n: &str| columns.iter().any(|c| c == n);
            let axes = run
                .cfg
                .axes
                .iter()
                .filter(|a| has(&a.output) && has(&a.reference))
                .map(|a| {
                    (
                        a.name.clone(),
                        crate::spec::display_of(run.variable(&a.output)),
                    )
                })
                .collect();
            self.line = Some(ProgressLine::start(
                run.board.clone(),
                run.stop,
                axes,
                self.loop_cpu,
            ));
        }
    }

    fn finish(&mut self, end: &mut RunEnd, _dir: Option<&Path>) -> Result<Vec<PathBuf>> {
        if let Some(l) = self.line.take() {
            l.finish();
        }
        if let Some(server) = self.server.take() {
            server.finish(Ending::of(end.error.as_deref(), end.note.as_deref()));
        }
        Ok(Vec::new())
    }
}
