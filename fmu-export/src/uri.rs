//! `fmuResourceLocation`: a `file:` URI, in any of the forms importers pass.

use std::path::PathBuf;

/// Accepts `file:///p`, `file:/p` and `file://localhost/p`, percent-decoded. Other schemes and
/// hosts give `None` (the models of this project need no resources, so that is only logged).
pub fn resource_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let path = if let Some(r) = rest.strip_prefix("//") {
        // authority: empty or localhost
        let (host, p) = r.split_at(r.find('/')?);
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return None;
        }
        p
    } else {
        rest
    };
    if !path.starts_with('/') {
        return None;
    }
    Some(PathBuf::from(percent_decode(path)?))
}

fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_file_uri_forms() {
        let p = Some(PathBuf::from("/tmp/a b/resources"));
        assert_eq!(resource_path("file:///tmp/a%20b/resources"), p);
        assert_eq!(resource_path("file:/tmp/a%20b/resources"), p);
        assert_eq!(resource_path("file://localhost/tmp/a%20b/resources"), p);
        assert_eq!(resource_path("file://host/tmp"), None);
        assert_eq!(resource_path("http://x/tmp"), None);
        assert_eq!(resource_path("file:///bad%2"), None);
    }
}
