//! Watching and steering a run while it goes: a progress line on the terminal and, with
//! `--live [ADDR]`, a page in the browser (live plots, the run's state, reference and
//! tunable-parameter changes, STOP).
//!
//! The loop never waits on either: it stores its figures into a [`board::Board`] of atomics
//! and its rows into a wait-free ring ([`link`]); the page's commands reach it through another
//! ring and are applied at a communication point by the master's steering
//! ([`cosim::steer`]), each logged in results.csv's `live_change` column. The server
//! ([`server`]) and the terminal line ([`terminal`]) run on threads of their own, kept off the
//! loop's CPU when it is pinned.

pub mod board;
pub mod link;
mod page;
pub mod server;
pub mod spec;
pub mod terminal;

use clap::Args;

/// Where `--live` serves without an address: this machine only.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8050";

/// The text column of results.csv that logs each change made from the page.
pub const CHANGE_COLUMN: &str = "live_change";

/// `--live` and `--quiet`, for the commands that run one experiment in real time.
#[derive(Debug, Clone, Default, Args)]
pub struct LiveArgs {
    /// Serve a live view of the run (plots, state, reference and parameter changes, STOP) at
    /// this address; without one at 127.0.0.1:8050, reachable from this machine only.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = DEFAULT_ADDR)]
    pub live: Option<String>,
    /// No progress line on the terminal during a wall-clock run.
    #[arg(long)]
    pub quiet: bool,
}

/// What a run needs to serve its live view.
#[derive(Debug, Clone)]
pub struct LiveOptions {
    pub addr: String,
    /// How the run is paced, for the page's header.
    pub about: String,
}

impl LiveArgs {
    /// The live view asked for, if any, with the page's header text.
    pub fn options(&self, about: String) -> Option<LiveOptions> {
        self.live.as_ref().map(|addr| LiveOptions {
            addr: addr.clone(),
            about,
        })
    }
}
