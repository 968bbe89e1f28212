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

pub mod access;
pub mod board;
mod http;
pub mod link;
mod page;
pub mod server;
pub mod spec;
pub mod terminal;

use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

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
    /// The live view's token from this file (at least 32 characters of A-Z a-z 0-9 - _ . ~)
    /// instead of a fresh random one each run. Whoever has the token can steer the run.
    #[arg(long, value_name = "FILE", requires = "live")]
    pub live_token: Option<PathBuf>,
    /// A host name the live view answers to besides its address, localhost and the loopback
    /// addresses (e.g. the rig's DNS name when it is served on the network); repeatable.
    #[arg(long, value_name = "NAME", requires = "live")]
    pub live_allow_host: Vec<String>,
    /// Let anyone who reaches the live view watch its plots and state without the token
    /// (commands always need it).
    #[arg(long, requires = "live")]
    pub live_public_view: bool,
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
    /// Who may watch and steer it.
    pub access: access::Access,
}

impl LiveArgs {
    /// The live view asked for, if any, with the page's header text: its token read or
    /// drawn, its host names checked.
    pub fn options(&self, about: String) -> Result<Option<LiveOptions>> {
        let Some(addr) = &self.live else {
            return Ok(None);
        };
        let token = match &self.live_token {
            Some(path) => access::Token::from_file(path)?,
            None => access::Token::generate()?,
        };
        let mut allow_hosts = Vec::new();
        for h in &self.live_allow_host {
            let name = h.trim().to_ascii_lowercase();
            let plain = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '.');
            if name.is_empty() || !name.chars().all(plain) {
                anyhow::bail!(
                    "--live-allow-host {h:?}: give a host name (letters, digits, '-' and '.'), \
                     without a port or scheme"
                );
            }
            allow_hosts.push(name);
        }
        Ok(Some(LiveOptions {
            addr: addr.clone(),
            about,
            access: access::Access {
                token,
                allow_hosts,
                public_view: self.live_public_view,
            },
        }))
    }
}
