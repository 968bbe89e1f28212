#![warn(missing_docs)]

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
//!
//! The command line's request becomes a view only when it names an address; its token is then
//! read from a file (at least [`access::MIN_TOKEN_CHARS`] URL-safe characters) or drawn, and
//! every request is checked by [`access::Access`] before it is served:
//!
//! ```
//! use live::LiveRequest;
//! use live::access::Need;
//! use std::io::Write;
//!
//! // No address: no page.
//! assert!(LiveRequest::default().options("paced".into()).unwrap().is_none());
//!
//! // A token too short to guess is refused.
//! let mut short = tempfile::NamedTempFile::new().unwrap();
//! writeln!(short, "secret").unwrap();
//! let req = LiveRequest {
//!     addr: Some(live::DEFAULT_ADDR.into()),
//!     token_file: Some(short.path().into()),
//!     ..LiveRequest::default()
//! };
//! assert!(req.options("paced".into()).is_err());
//!
//! let token = "0123456789abcdef0123456789abcdef";
//! let mut file = tempfile::NamedTempFile::new().unwrap();
//! writeln!(file, "{token}").unwrap();
//! let req = LiveRequest { token_file: Some(file.path().into()), ..req };
//! let live = req.options("paced".into()).unwrap().expect("an address was given");
//! assert_eq!(live.addr, "127.0.0.1:8050");
//!
//! // The page needs the right Host only; steering needs the token and a JSON body too.
//! let bound = live.addr.parse().unwrap();
//! let bearer = format!("Bearer {token}");
//! let headers = |auth: Option<&str>| {
//!     let auth = auth.map(str::to_string);
//!     move |name: &str| match name {
//!         "host" => Some("localhost:8050".to_string()),
//!         "content-type" => Some("application/json".to_string()),
//!         "authorization" => auth.clone(),
//!         _ => None,
//!     }
//! };
//! assert!(live.access.check(bound, Need::Page, &headers(None)).is_ok());
//! assert_eq!(live.access.check(bound, Need::Steer, &headers(None)).unwrap_err().status, 401);
//! assert!(live.access.check(bound, Need::Steer, &headers(Some(&bearer))).is_ok());
//! // A name that only resolves here (DNS rebinding) is not this server's.
//! let rebound = |name: &str| (name == "host").then(|| "evil.example:8050".to_string());
//! assert_eq!(live.access.check(bound, Need::Page, &rebound).unwrap_err().status, 421);
//! ```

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
    /// The address to serve at (`HOST:PORT`).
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
