//! One HTTP/1.1 request per connection, read within fixed bounds (`httparse` parses the head):
//! the request line and headers at most [`Limits::head`] bytes and [`Limits::headers`]
//! lines (431 past them), a body of at most [`Limits::body`] bytes with its length given
//! (413, 411), and the whole request within [`Limits::time`] (408). Nothing a client sends
//! makes the process hold more than these, or wait longer.

use std::io::{self, Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

/// How much of a request is read, and for how long.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Request line and headers, in bytes.
    pub head: usize,
    /// Header lines.
    pub headers: usize,
    /// Body bytes.
    pub body: usize,
    /// Time from the connection to the request's last byte.
    pub time: Duration,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            head: 8 * 1024,
            headers: 32,
            body: 1024,
            time: Duration::from_secs(5),
        }
    }
}

/// A request as read.
#[derive(Debug, Clone)]
pub struct Request {
    pub method: String,
    /// The path, without the query.
    pub path: String,
    /// Header names in lower case, values as sent (lossily UTF-8).
    pub headers: Vec<(String, String)>,
    pub body: Vec<u8>,
}

impl Request {
    /// The first header of that (lower-case) name.
    pub fn header(&self, name: &str) -> Option<String> {
        self.headers
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.clone())
    }
}

/// Why no request came: the client left (nothing to answer), or what to answer it.
#[derive(Debug)]
pub enum ReadError {
    Gone,
    Refuse(u16, &'static str, String),
}

fn refuse(status: u16, kind: &'static str, why: String) -> ReadError {
    ReadError::Refuse(status, kind, why)
}

/// Reads one request from `stream` within `limits`.
pub fn read_request(stream: &mut TcpStream, limits: Limits) -> Result<Request, ReadError> {
    let started = Instant::now();
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 2048];
    let too_slow = || {
        refuse(
            408,
            "slow",
            format!(
                "the request did not arrive within {} s",
                limits.time.as_secs()
            ),
        )
    };
    // Read until the head is complete.
    let (head_len, method, path, headers) = loop {
        let left = limits.time.saturating_sub(started.elapsed());
        if left.is_zero() {
            return Err(too_slow());
        }
        let _ = stream.set_read_timeout(Some(left));
        let room = (limits.head + 1).saturating_sub(buf.len()).min(chunk.len());
        let n = match stream.read(&mut chunk[..room]) {
            Ok(0) => return Err(ReadError::Gone),
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                return Err(too_slow());
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(_) => return Err(ReadError::Gone),
        };
        buf.extend_from_slice(&chunk[..n]);
        let mut slots = vec![httparse::EMPTY_HEADER; limits.headers];
        let mut req = httparse::Request::new(&mut slots);
        match req.parse(&buf) {
            Ok(httparse::Status::Complete(len)) => {
                let headers = req
                    .headers
                    .iter()
                    .map(|h| {
                        (
                            h.name.to_ascii_lowercase(),
                            String::from_utf8_lossy(h.value).into_owned(),
                        )
                    })
                    .collect::<Vec<_>>();
                let method = req.method.unwrap_or("").to_string();
                let path = req.path.unwrap_or("").to_string();
                break (len, method, path, headers);
            }
            Ok(httparse::Status::Partial) if buf.len() > limits.head => {
                return Err(refuse(
                    431,
                    "head-size",
                    format!(
                        "the request line and headers are longer than {} bytes",
                        limits.head
                    ),
                ));
            }
            Ok(httparse::Status::Partial) => {}
            Err(httparse::Error::TooManyHeaders) => {
                return Err(refuse(
                    431,
                    "head-size",
                    format!("more than {} header lines", limits.headers),
                ));
            }
            Err(e) => {
                return Err(refuse(
                    400,
                    "malformed",
                    format!("not an HTTP request: {e}"),
                ));
            }
        }
    };
    let request = Request {
        method,
        path: path.split('?').next().unwrap_or("").to_string(),
        headers,
        body: Vec::new(),
    };
    if request.header("transfer-encoding").is_some() {
        return Err(refuse(
            411,
            "body",
            "a body is sent with its Content-Length, not chunked".into(),
        ));
    }
    let length = match request.header("content-length") {
        None => 0,
        Some(v) => match v.trim().parse::<usize>() {
            Ok(n) => n,
            Err(_) => {
                return Err(refuse(
                    400,
                    "body",
                    format!("Content-Length '{v}' is not a number"),
                ));
            }
        },
    };
    if length > limits.body {
        return Err(refuse(
            413,
            "body",
            format!(
                "a body is at most {} bytes (this one {length})",
                limits.body
            ),
        ));
    }
    let mut body = buf.split_off(head_len);
    if body.len() > length {
        return Err(refuse(
            400,
            "body",
            "more bytes than Content-Length says".into(),
        ));
    }
    while body.len() < length {
        let left = limits.time.saturating_sub(started.elapsed());
        if left.is_zero() {
            return Err(too_slow());
        }
        let _ = stream.set_read_timeout(Some(left));
        let want = (length - body.len()).min(chunk.len());
        match stream.read(&mut chunk[..want]) {
            Ok(0) => return Err(ReadError::Gone),
            Ok(n) => body.extend_from_slice(&chunk[..n]),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                return Err(too_slow());
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(_) => return Err(ReadError::Gone),
        }
    }
    Ok(Request { body, ..request })
}

fn reason(status: u16) -> &'static str {
    match status {
        200 => "OK",
        202 => "Accepted",
        400 => "Bad Request",
        401 => "Unauthorized",
        403 => "Forbidden",
        404 => "Not Found",
        405 => "Method Not Allowed",
        408 => "Request Timeout",
        409 => "Conflict",
        411 => "Length Required",
        413 => "Content Too Large",
        415 => "Unsupported Media Type",
        421 => "Misdirected Request",
        429 => "Too Many Requests",
        431 => "Request Header Fields Too Large",
        503 => "Service Unavailable",
        _ => "Internal Server Error",
    }
}

/// The headers every answer carries: no caching, no sniffing, no referrer (the page's URL
/// holds the token), never framed by another page, and the connection closed after it.
const COMMON: &str = "Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\n\
                      Referrer-Policy: no-referrer\r\nX-Frame-Options: DENY\r\n\
                      Connection: close\r\n";

/// The page's own policy: scripts, styles and connections from this server only.
pub const PAGE_POLICY: &str = "Content-Security-Policy: default-src 'none'; script-src 'self'; \
     style-src 'self' 'unsafe-inline'; connect-src 'self'; img-src 'self' data:; \
     frame-ancestors 'none'; base-uri 'none'; form-action 'none'\r\n";

/// A complete answer: status, type, body, and `extra` header lines (each ending in CRLF).
pub fn respond(
    stream: &mut TcpStream,
    status: u16,
    ctype: &str,
    extra: &str,
    body: &[u8],
) -> io::Result<()> {
    let head = format!(
        "HTTP/1.1 {status} {}\r\nContent-Type: {ctype}\r\nContent-Length: {}\r\n{COMMON}{extra}\r\n",
        reason(status),
        body.len()
    );
    stream.write_all(head.as_bytes())?;
    stream.write_all(body)?;
    stream.flush()
}

/// The head of an event stream (its body follows as long as the connection lasts).
pub fn stream_head() -> String {
    format!("HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\n{COMMON}\r\nretry: 1000\n\n")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::net::TcpListener;

    /// Sends `bytes` to a fresh server connection (then keeps it open for `hold`) and reads
    /// the request on the server side.
    fn serve(bytes: Vec<u8>, limits: Limits, hold: Duration) -> Result<Request, ReadError> {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap();
        let client = std::thread::spawn(move || {
            let mut c = TcpStream::connect(addr).unwrap();
            let _ = c.write_all(&bytes);
            std::thread::sleep(hold);
        });
        let (mut s, _) = listener.accept().unwrap();
        let r = read_request(&mut s, limits);
        drop(s);
        client.join().unwrap();
        r
    }

    fn status(r: Result<Request, ReadError>) -> u16 {
        match r {
            Ok(_) => 200,
            Err(ReadError::Refuse(code, _, _)) => code,
            Err(ReadError::Gone) => 0,
        }
    }

    #[test]
    fn a_request_with_a_body_is_read_whole() {
        let r = serve(
            b"POST /api/command?x=1 HTTP/1.1\r\nHost: h\r\nContent-Type: application/json\r\n\
              Content-Length: 4\r\n\r\n{\"a\"}"
                .to_vec(),
            Limits::default(),
            Duration::ZERO,
        );
        // One byte more than announced is refused, not read into the next request.
        assert_eq!(status(r), 400);
        let r = serve(
            b"POST /api/command?x=1 HTTP/1.1\r\nHost: h\r\nContent-Length: 5\r\n\r\n{\"a\"}"
                .to_vec(),
            Limits::default(),
            Duration::ZERO,
        )
        .unwrap();
        assert_eq!(
            (r.method.as_str(), r.path.as_str()),
            ("POST", "/api/command")
        );
        assert_eq!(r.header("host").as_deref(), Some("h"));
        assert_eq!(r.body, b"{\"a\"}");
    }

    #[test]
    fn heads_past_the_limit_are_refused_after_reading_no_more_than_it() {
        let limits = Limits::default();
        let mut big = b"GET / HTTP/1.1\r\nHost: h\r\nX-Big: ".to_vec();
        big.extend(std::iter::repeat_n(b'a', 10 << 20));
        assert_eq!(status(serve(big, limits, Duration::ZERO)), 431);
        let mut many = b"GET / HTTP/1.1\r\nHost: h\r\n".to_vec();
        for k in 0..40 {
            many.extend(format!("X-{k}: 1\r\n").bytes());
        }
        many.extend(b"\r\n");
        assert_eq!(status(serve(many, limits, Duration::ZERO)), 431);
        let body = b"POST / HTTP/1.1\r\nHost: h\r\nContent-Length: 2000\r\n\r\n".to_vec();
        assert_eq!(status(serve(body, limits, Duration::ZERO)), 413);
        let chunked = b"POST / HTTP/1.1\r\nHost: h\r\nTransfer-Encoding: chunked\r\n\r\n".to_vec();
        assert_eq!(status(serve(chunked, limits, Duration::ZERO)), 411);
        assert_eq!(
            status(serve(
                b"\x16\x03\x01 hello".to_vec(),
                limits,
                Duration::ZERO
            )),
            400
        );
    }

    #[test]
    fn a_client_that_stalls_is_let_go_at_the_deadline() {
        let limits = Limits {
            time: Duration::from_millis(300),
            ..Limits::default()
        };
        // Half a head, then nothing: refused as too slow, not waited for.
        let r = serve(
            b"GET / HTTP/1.1\r\nHo".to_vec(),
            limits,
            Duration::from_secs(2),
        );
        assert_eq!(status(r), 408);
        // A body announced and never sent.
        let r = serve(
            b"POST / HTTP/1.1\r\nHost: h\r\nContent-Length: 10\r\n\r\n{".to_vec(),
            limits,
            Duration::from_secs(2),
        );
        assert_eq!(status(r), 408);
        // A client that connects and leaves is no request to answer.
        assert_eq!(status(serve(Vec::new(), limits, Duration::ZERO)), 0);
    }
}
