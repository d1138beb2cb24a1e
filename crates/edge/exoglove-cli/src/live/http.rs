//! A minimal HTTP/1.1 client for one request to a running `exoglove run`'s
//! control endpoint on loopback (`exoglove stop` through the run file).
//!
//! Hand-written over `std::net::TcpStream` rather than an HTTP crate: one
//! POST without a body to 127.0.0.1, `Connection: close`, the answer read to
//! its end; a client crate (and its TLS and async stacks) would be the
//! largest dependency of the binary for twenty lines.

use anyhow::{Context, Result, bail};
use std::io::{Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

/// The answer: status code and JSON body (`null` if it is not JSON).
#[derive(Debug)]
pub struct Answer {
    /// HTTP status code.
    pub status: u16,
    /// The body as JSON.
    pub body: serde_json::Value,
}

/// `POST {base}{path}` with `X-Exoglove-Token: token` and body `{}`.
/// `base` must be `http://HOST:PORT`.
pub fn post(base: &str, path: &str, token: &str, timeout: Duration) -> Result<Answer> {
    let host = base
        .strip_prefix("http://")
        .map(|h| h.trim_end_matches('/'))
        .with_context(|| format!("{base}: not an http:// URL"))?;
    let addr = host
        .to_socket_addrs()
        .with_context(|| format!("{base}: bad address"))?
        .next()
        .with_context(|| format!("{base}: no address"))?;
    let mut s = TcpStream::connect_timeout(&addr, timeout)
        .with_context(|| format!("cannot connect to {base}"))?;
    s.set_read_timeout(Some(timeout))?;
    s.set_write_timeout(Some(timeout))?;
    write!(
        s,
        "POST {path} HTTP/1.1\r\nHost: {host}\r\nX-Exoglove-Token: {token}\r\nContent-Type: application/json\r\nContent-Length: 2\r\nConnection: close\r\n\r\n{{}}"
    )?;
    let mut raw = Vec::new();
    s.read_to_end(&mut raw)
        .with_context(|| format!("no answer from {base}{path}"))?;
    let text = String::from_utf8_lossy(&raw);
    let Some((head, body)) = text.split_once("\r\n\r\n") else {
        bail!("{base}{path}: malformed answer");
    };
    let status = head
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .with_context(|| format!("{base}{path}: malformed status line"))?;
    let body = if head
        .to_ascii_lowercase()
        .contains("transfer-encoding: chunked")
    {
        dechunk(body)
    } else {
        body.to_owned()
    };
    Ok(Answer {
        status,
        body: serde_json::from_str(&body).unwrap_or(serde_json::Value::Null),
    })
}

/// The body of a chunked answer.
fn dechunk(mut s: &str) -> String {
    let mut out = String::new();
    while let Some((size, rest)) = s.split_once("\r\n") {
        let Ok(n) = usize::from_str_radix(size.trim(), 16) else {
            break;
        };
        if n == 0 || rest.len() < n {
            break;
        }
        out.push_str(&rest[..n]);
        s = rest[n..].trim_start_matches("\r\n");
    }
    out
}
