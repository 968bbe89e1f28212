//! Watching and steering a run while it goes: a progress line on the terminal and, with
//! `--live [ADDR]`, a page in the browser (live plots, the run's state, reference and
//! tunable-parameter changes, STOP).
//!
//! The loop never waits on either: it stores its figures into a board of atomics
//! ([`experiment::board::Board`])
//! and its rows into a wait-free ring ([`link`]); the page's commands reach it through another
//! ring and are applied at a communication point by the master's steering
//! ([`cosim::steer`]), each logged in results.csv's `live_change` column. The server
//! ([`server`]) and the terminal line ([`terminal`]) run on threads of their own, kept off the
//! loop's CPU when it is pinned.

pub mod access;
mod http;
pub mod link;
mod page;
pub mod server;
pub mod spec;
pub mod terminal;

mod watch;

pub use watch::Watch;

use anyhow::Result;
use std::path::{Path, PathBuf};

/// Where `--live` serves without an address: this machine only.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8050";

/// The text column of results.csv that logs each change made from the page.
pub const CHANGE_COLUMN: &str = "live_change";

/// The live view as the command line asks for it (`--live [ADDR]`, `--live-token`,
/// `--live-allow-host`, `--live-public-view`, `--quiet`).
#[derive(Debug, Clone, Default)]
pub struct LiveRequest {
    /// Serve at this address ([`DEFAULT_ADDR`] when asked without one); none: no page.
    pub addr: Option<String>,
    /// The token from this file instead of a fresh random one.
    pub token_file: Option<PathBuf>,
    /// Host names the page answers to besides its address and the loopback names.
    pub allow_host: Vec<String>,
    /// Anyone who reaches the page may watch without the token.
    pub public_view: bool,
    /// No progress line on the terminal during a wall-clock run.
    pub quiet: bool,
}

impl LiveRequest {
    /// The live view asked for, if any, with the page's header text: its token read or
    /// drawn, its host names checked.
    pub fn options(&self, about: String) -> Result<Option<LiveOptions>> {
        match &self.addr {
            Some(addr) => LiveOptions::new(
                addr,
                about,
                self.token_file.as_deref(),
                &self.allow_host,
                self.public_view,
            )
            .map(Some),
            None => Ok(None),
        }
    }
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

impl LiveOptions {
    /// The live view at `addr`, with the page's header text: its token read from
    /// `token_file` or drawn, the extra host names checked.
    pub fn new(
        addr: &str,
        about: String,
        token_file: Option<&Path>,
        allow_host: &[String],
        public_view: bool,
    ) -> Result<LiveOptions> {
        let token = match token_file {
            Some(path) => access::Token::from_file(path)?,
            None => access::Token::generate()?,
        };
        let mut allow_hosts = Vec::new();
        for h in allow_host {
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
        Ok(LiveOptions {
            addr: addr.to_string(),
            about,
            access: access::Access {
                token,
                allow_hosts,
                public_view,
            },
        })
    }
}
