//! Who may read and steer a live view. A page served on loopback is reachable from every web
//! page the operator opens, so every request is checked before it is routed:
//!
//! - **Host** (DNS rebinding: a hostile name that resolves to 127.0.0.1): only the bound
//!   address, `localhost`, `127.0.0.1`, `[::1]` and names given with `--live-allow-host`; on
//!   an unspecified address (`0.0.0.0`, `[::]`) any IP literal too, as a literal cannot be
//!   rebound. The port is not checked, so an SSH tunnel to another local port still works.
//! - **the token** (a secret of the run, 256 random bits, printed in the page's URL): every
//!   API call and the event stream carry it in an `Authorization: Bearer` header, which a
//!   foreign page can neither read nor have the browser add (no cookie rides along), and
//!   which makes a cross-origin request need a CORS preflight that this server never grants.
//! - **Origin**: a browser's request from another origin is refused outright.
//! - **Content-Type**: a command is `application/json` only: the "simple" bodies a foreign
//!   form or a `no-cors` fetch can send (`text/plain`, form encodings) are refused unread.
//!
//! `--live-public-view` lets the plots and state be watched without the token; commands
//! always need it.

use anyhow::{Context, Result, bail};
use std::net::{IpAddr, SocketAddr};
use std::path::Path;

/// Random bytes in a generated token (hex-encoded in the URL).
const TOKEN_BYTES: usize = 32;
/// The shortest token `--live-token` takes: 128 bits of hex, or more of another alphabet.
pub const MIN_TOKEN_CHARS: usize = 32;
/// Characters a token may hold: those a URL carries unescaped.
fn token_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.' | '~')
}

/// The run's secret.
#[derive(Clone)]
pub struct Token(String);

impl std::fmt::Debug for Token {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Token(…)")
    }
}

impl Token {
    /// A fresh token from the operating system's random source.
    pub fn generate() -> Result<Token> {
        let mut bytes = [0u8; TOKEN_BYTES];
        getrandom::fill(&mut bytes)
            .map_err(|e| anyhow::anyhow!("drawing the live view's token: {e}"))?;
        Ok(Token(bytes.iter().map(|b| format!("{b:02x}")).collect()))
    }

    /// A fixed token from `--live-token FILE` (its first line, without surrounding blanks).
    pub fn from_file(path: &Path) -> Result<Token> {
        let text = cosim::file::read_text(path, 4096)
            .with_context(|| format!("--live-token {}", path.display()))?;
        let t = text.trim();
        if t.len() < MIN_TOKEN_CHARS || !t.chars().all(token_char) {
            bail!(
                "--live-token {}: a token is at least {MIN_TOKEN_CHARS} characters of \
                 A-Z a-z 0-9 - _ . ~ (128 bits or more; e.g. `openssl rand -hex 32`)",
                path.display()
            );
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            if let Ok(m) = std::fs::metadata(path)
                && m.permissions().mode() & 0o077 != 0
            {
                log::warn!(
                    "--live-token {}: other users can read it (mode {:o}); whoever reads the \
                     token can steer the run (chmod 600 it)",
                    path.display(),
                    m.permissions().mode() & 0o777
                );
            }
        }
        Ok(Token(t.to_string()))
    }

    /// The token's text, as the page's URL carries it.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// Whether `given` is this token, in time independent of where they differ.
    pub fn matches(&self, given: &str) -> bool {
        let (a, b) = (self.0.as_bytes(), given.as_bytes());
        a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
    }
}

/// The settings of `--live-token`, `--live-allow-host`, `--live-public-view`.
#[derive(Debug, Clone)]
pub struct Access {
    /// The run's secret, needed to steer and (unless the view is public) to watch.
    pub token: Token,
    /// Host names accepted besides the bound address and loopback's names (lower case).
    pub allow_hosts: Vec<String>,
    /// Whether the plots and state may be read without the token.
    pub public_view: bool,
}

/// Why a request was refused: its HTTP status and the reason told to the client and logged.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Refusal {
    /// The HTTP status to answer with (400, 401, 403, 415, 421).
    pub status: u16,
    /// A short name of the kind, so each kind is logged once.
    pub kind: &'static str,
    /// What was wrong and what the request needs instead.
    pub reason: String,
}

fn refuse(status: u16, kind: &'static str, reason: String) -> Refusal {
    Refusal {
        status,
        kind,
        reason,
    }
}

/// What a route needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Need {
    /// The page and its static assets: nothing secret, only the Host check.
    Page,
    /// `/api/info`, `/events`: the token, unless the view is public.
    Read,
    /// `POST /api/command`: the token, a JSON body, no foreign origin.
    Steer,
}

/// The host part of a `Host` header value (`name`, `name:port`, `[v6]`, `[v6]:port`), lower
/// case; `None` when it is malformed.
fn host_name(host: &str) -> Option<String> {
    let host = host.trim();
    let name = if let Some(rest) = host.strip_prefix('[') {
        let (inside, after) = rest.split_once(']')?;
        if !(after.is_empty() || after.strip_prefix(':').is_some_and(is_port)) {
            return None;
        }
        return Some(format!("[{}]", inside.to_ascii_lowercase()));
    } else {
        match host.rsplit_once(':') {
            Some((n, port)) if is_port(port) => n,
            Some(_) => return None,
            None => host,
        }
    };
    (!name.is_empty()).then(|| name.to_ascii_lowercase())
}

fn is_port(p: &str) -> bool {
    !p.is_empty() && p.len() <= 5 && p.bytes().all(|b| b.is_ascii_digit())
}

/// An IP literal as a `Host` names it (`[::1]` for IPv6).
fn literal(name: &str) -> Option<IpAddr> {
    match name.strip_prefix('[').and_then(|n| n.strip_suffix(']')) {
        Some(v6) => v6.parse().ok(),
        None => name.parse::<std::net::Ipv4Addr>().ok().map(IpAddr::V4),
    }
}

impl Access {
    /// Whether a `Host` header names this server.
    fn host_allowed(&self, bound: SocketAddr, name: &str) -> bool {
        if matches!(name, "localhost" | "127.0.0.1" | "[::1]")
            || self.allow_hosts.iter().any(|h| h == name)
        {
            return true;
        }
        match literal(name) {
            Some(_) if bound.ip().is_unspecified() => true,
            Some(ip) => ip == bound.ip(),
            None => false,
        }
    }

    /// Checks one request's headers (`header` looks one up by lower-case name) for a route.
    pub fn check(
        &self,
        bound: SocketAddr,
        need: Need,
        header: &dyn Fn(&str) -> Option<String>,
    ) -> Result<(), Refusal> {
        let host = header("host")
            .ok_or_else(|| refuse(400, "no-host", "a Host header is required".into()))?;
        let name = host_name(&host).ok_or_else(|| {
            refuse(
                400,
                "bad-host",
                format!("the Host header '{host}' is malformed"),
            )
        })?;
        if !self.host_allowed(bound, &name) {
            return Err(refuse(
                421,
                "host",
                format!(
                    "Host '{host}' is not this server's name (the bound address, localhost, \
                     127.0.0.1 or [::1]; others only with --live-allow-host NAME): a foreign \
                     name that resolves here is how a hostile page would reach it"
                ),
            ));
        }
        if need == Need::Page {
            return Ok(());
        }
        // A browser names the page a request comes from: only this server's own pages may
        // call it (a request without Origin is not a browser's cross-site one).
        if let Some(origin) = header("origin") {
            let own = format!("http://{}", host.trim()).to_ascii_lowercase();
            if origin.trim().to_ascii_lowercase() != own {
                return Err(refuse(
                    403,
                    "origin",
                    format!(
                        "requests from another page's origin ({origin}) are refused: only the \
                         live view's own page ({own}) may use its API"
                    ),
                ));
            }
        }
        if need == Need::Steer {
            let json = header("content-type").is_some_and(|c| {
                c.split(';')
                    .next()
                    .is_some_and(|m| m.trim().eq_ignore_ascii_case("application/json"))
            });
            if !json {
                return Err(refuse(
                    415,
                    "content-type",
                    "a command is sent as Content-Type: application/json".into(),
                ));
            }
        }
        if need == Need::Read && self.public_view {
            return Ok(());
        }
        let given = header("authorization");
        let ok = given
            .as_deref()
            .and_then(|a| a.trim().strip_prefix("Bearer "))
            .is_some_and(|t| self.token.matches(t.trim()));
        if !ok {
            let what = if need == Need::Steer {
                "steering the run"
            } else {
                "watching the run"
            };
            let why = if given.is_some() {
                "a wrong token"
            } else {
                "no token"
            };
            return Err(refuse(
                401,
                "token",
                format!(
                    "{why}: {what} needs the run's token (the URL printed on the terminal, \
                     `?token=…`), sent as Authorization: Bearer"
                ),
            ));
        }
        Ok(())
    }
}

/// The warning for an address other machines can reach, if it is one.
pub fn exposure_warning(bound: SocketAddr, public_view: bool) -> Option<String> {
    if bound.ip().is_loopback() {
        return None;
    }
    let whom = if bound.ip().is_unspecified() {
        "every network this machine is on"
    } else {
        "the network of that address"
    };
    let watch = if public_view {
        "anyone who reaches it can watch the run (--live-public-view), and "
    } else {
        ""
    };
    Some(format!(
        "the live view at {bound} is served to {whom}: {watch}anyone who has the token can \
         change references and parameters and stop the rig, and plain HTTP carries the token \
         unencrypted. Where you can, serve 127.0.0.1 and reach it through an SSH tunnel \
         (ssh -L 8050:127.0.0.1:8050 THIS-HOST)"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn access(public_view: bool) -> Access {
        Access {
            token: Token("a".repeat(64)),
            allow_hosts: vec!["rig.lab".into()],
            public_view,
        }
    }

    fn check(a: &Access, bound: &str, need: Need, headers: &[(&str, &str)]) -> Result<(), Refusal> {
        let h: Vec<(String, String)> = headers
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        a.check(bound.parse().unwrap(), need, &|name| {
            h.iter().find(|(k, _)| k == name).map(|(_, v)| v.clone())
        })
    }

    const BEARER: &str = "Bearer aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa";

    #[test]
    fn host_names_of_loopback_the_bound_address_and_allowed_names_pass() {
        let a = access(false);
        for host in [
            "127.0.0.1:8050",
            "localhost:8050",
            "LOCALHOST",
            "[::1]:8050",
            "rig.lab:9000",
        ] {
            assert_eq!(
                check(&a, "127.0.0.1:8050", Need::Page, &[("host", host)]),
                Ok(()),
                "{host}"
            );
        }
        let bound = "192.168.1.5:8050";
        assert!(check(&a, bound, Need::Page, &[("host", "192.168.1.5:8050")]).is_ok());
        assert_eq!(
            check(&a, bound, Need::Page, &[("host", "10.0.0.1:8050")])
                .unwrap_err()
                .status,
            421
        );
        // Bound to every address: any IP literal (none can be rebound), but no other name.
        assert!(check(&a, "0.0.0.0:8050", Need::Page, &[("host", "10.0.0.1:8050")]).is_ok());
        for host in [
            "evil.example:8050",
            "127.0.0.1.evil.example",
            "localhost.evil",
        ] {
            let e = check(&a, "0.0.0.0:8050", Need::Page, &[("host", host)]).unwrap_err();
            assert_eq!((e.status, e.kind), (421, "host"), "{host}");
            assert!(e.reason.contains(host), "{e:?}");
        }
        assert_eq!(
            check(&a, "127.0.0.1:1", Need::Page, &[]).unwrap_err().kind,
            "no-host"
        );
        for bad in ["a:b:c", "[::1", "x:99999999", ""] {
            let e = check(&a, "127.0.0.1:1", Need::Page, &[("host", bad)]).unwrap_err();
            assert_eq!(e.status, 400, "{bad}: {e:?}");
        }
    }

    #[test]
    fn the_api_needs_the_token_in_a_bearer_header() {
        let a = access(false);
        let host = ("host", "127.0.0.1:8050");
        assert!(
            check(
                &a,
                "127.0.0.1:8050",
                Need::Read,
                &[host, ("authorization", BEARER)]
            )
            .is_ok()
        );
        let e = check(&a, "127.0.0.1:8050", Need::Read, &[host]).unwrap_err();
        assert_eq!((e.status, e.kind), (401, "token"));
        assert!(e.reason.starts_with("no token"), "{e:?}");
        let wrong = format!("{}b", &BEARER[..BEARER.len() - 1]);
        let e = check(
            &a,
            "127.0.0.1:8050",
            Need::Read,
            &[host, ("authorization", &wrong)],
        )
        .unwrap_err();
        assert!(e.reason.starts_with("a wrong token"), "{e:?}");
        // A prefix of the token is not the token.
        let short = &BEARER[..BEARER.len() - 1];
        assert!(
            check(
                &a,
                "127.0.0.1:8050",
                Need::Read,
                &[host, ("authorization", short)]
            )
            .is_err()
        );
        // A public view is read without it; steering never is.
        let p = access(true);
        assert!(check(&p, "127.0.0.1:8050", Need::Read, &[host]).is_ok());
        let json = ("content-type", "application/json");
        assert_eq!(
            check(&p, "127.0.0.1:8050", Need::Steer, &[host, json])
                .unwrap_err()
                .status,
            401
        );
        assert!(
            check(
                &p,
                "127.0.0.1:8050",
                Need::Steer,
                &[host, json, ("authorization", BEARER)]
            )
            .is_ok()
        );
    }

    #[test]
    fn commands_are_json_from_the_pages_own_origin_only() {
        let a = access(false);
        let host = ("host", "127.0.0.1:8050");
        let auth = ("authorization", BEARER);
        for ctype in [
            "text/plain",
            "application/x-www-form-urlencoded",
            "multipart/form-data; boundary=x",
        ] {
            let e = check(
                &a,
                "127.0.0.1:8050",
                Need::Steer,
                &[host, auth, ("content-type", ctype)],
            )
            .unwrap_err();
            assert_eq!((e.status, e.kind), (415, "content-type"), "{ctype}");
        }
        let e = check(&a, "127.0.0.1:8050", Need::Steer, &[host, auth]).unwrap_err();
        assert_eq!(e.status, 415);
        let json = ("content-type", "application/json; charset=utf-8");
        assert!(check(&a, "127.0.0.1:8050", Need::Steer, &[host, auth, json]).is_ok());
        let own = ("origin", "http://127.0.0.1:8050");
        assert!(check(&a, "127.0.0.1:8050", Need::Steer, &[host, auth, json, own]).is_ok());
        for origin in [
            "http://evil.example",
            "null",
            "http://127.0.0.1:8051",
            "https://127.0.0.1:8050",
        ] {
            let e = check(
                &a,
                "127.0.0.1:8050",
                Need::Steer,
                &[host, auth, json, ("origin", origin)],
            )
            .unwrap_err();
            assert_eq!((e.status, e.kind), (403, "origin"), "{origin}");
            // The foreign origin is refused before the token is even looked at.
            let e = check(
                &a,
                "127.0.0.1:8050",
                Need::Read,
                &[host, ("origin", origin)],
            )
            .unwrap_err();
            assert_eq!(e.kind, "origin", "{origin}");
        }
    }

    #[test]
    fn generated_tokens_are_long_random_and_fixed_ones_checked() {
        let (a, b) = (Token::generate().unwrap(), Token::generate().unwrap());
        assert_eq!(a.as_str().len(), 64);
        assert!(a.as_str().chars().all(|c| c.is_ascii_hexdigit()));
        assert_ne!(a.as_str(), b.as_str());
        assert!(a.matches(a.as_str()) && !a.matches(b.as_str()) && !a.matches(""));
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("token");
        std::fs::write(&f, "short\n").unwrap();
        let e = Token::from_file(&f).unwrap_err().to_string();
        assert!(e.contains("at least 32 characters"), "{e}");
        std::fs::write(&f, format!("{}\n", "x y".repeat(20))).unwrap();
        assert!(Token::from_file(&f).is_err(), "a blank inside");
        let good = "0123456789abcdef0123456789abcdef";
        std::fs::write(&f, format!("  {good}\n")).unwrap();
        assert_eq!(Token::from_file(&f).unwrap().as_str(), good);
        assert!(
            format!("{:?}", Token::from_file(&f).unwrap())
                .find(good)
                .is_none()
        );
    }

    #[test]
    fn only_reachable_addresses_are_warned_about() {
        assert_eq!(
            exposure_warning("127.0.0.1:8050".parse().unwrap(), false),
            None
        );
        assert_eq!(exposure_warning("[::1]:8050".parse().unwrap(), false), None);
        let w = exposure_warning("0.0.0.0:8050".parse().unwrap(), true).unwrap();
        assert!(
            w.contains("every network") && w.contains("can watch"),
            "{w}"
        );
        let w = exposure_warning("192.168.1.5:8050".parse().unwrap(), false).unwrap();
        assert!(w.contains("token") && !w.contains("can watch"), "{w}");
    }
}
