//! The `hil-runner` command line: argument parsing ([`args`]), the commands ([`cli`]),
//! messages and exit codes, over the library crates that do the work —
//! `experiment` (experiment files, SSP, input files, loading FMUs, the run), `metrics`,
//! `figures`, `live`, `sweep`, `identify` and `hil` — and [`mod@bench`], the timing of the master
//! against a direct Rust loop and an FMPy script.

pub mod args;
pub mod bench;
pub mod cli;
pub mod info3;
pub mod output;
