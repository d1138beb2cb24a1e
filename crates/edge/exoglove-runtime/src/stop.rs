//! Stopping a glove now (vent every muscle, release every brake, latch):
//! through the running `exoglove run` that owns the device, when its run
//! file names it, so that the host that reads the glove sends the Stop on
//! its own link and sees the Ack; otherwise straight to the device. Either
//! way it succeeds only when the glove answered.

use crate::error::{Result, RuntimeError};
use exoglove_device::{DeviceSpec, StopConfirmation, send_stop};
use exoglove_protocol::AckResult;
use std::io::{Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

/// Stop frames sent straight to a device before giving up.
const ATTEMPTS: u32 = 3;
/// Wait for the glove's answer after each (3 x 350 ms: about 1 s).
const WAIT_EACH: Duration = Duration::from_millis(350);
/// How long a running host has to answer (it retries the glove itself).
const HOST_TIMEOUT: Duration = Duration::from_secs(8);

/// How the glove confirmed the Stop (as JSON: `confirmed` is `through_host`,
/// `acked` or `latched_in_sample`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "confirmed", rename_all = "snake_case")]
pub enum Stopped {
    /// The running host that owns the device stopped it on its own link.
    ThroughHost {
        /// That host's process.
        pid: u32,
        /// What it said.
        detail: String,
    },
    /// The glove acked the Stop frame.
    Acked {
        /// The link.
        link: String,
        /// How long the answer took, ms.
        waited_ms: f64,
    },
    /// The glove's samples show the latch.
    LatchedInSample {
        /// The link.
        link: String,
        /// How long the answer took, ms.
        waited_ms: f64,
    },
}

/// Sends Stop to `device` (as given: `serial:PATH` or `udp:HOST:PORT`) and
/// waits for the glove's answer; without one it is a failure.
pub fn stop_glove(device: &str) -> Result<Stopped> {
    let spec: DeviceSpec = device.parse()?;
    if spec == DeviceSpec::Sim {
        return Err(RuntimeError::plan(
            "--device sim is an in-process simulator; stop the process that runs it (Ctrl-C)",
        ));
    }
    if let Some(r) = crate::run_file::find_live_run(device) {
        return through_host(device, &r);
    }
    let mut link = (crate::connect::connector_for(&spec)?)().map_err(|e| RuntimeError::Failed {
        what: format!(
            "cannot open {device}: {e}: the glove may NOT be vented (a run with --no-web that owns it has no control endpoint: stop that run with Ctrl-C, which vents)"
        ),
    })?;
    let out = send_stop(link.as_mut(), ATTEMPTS, WAIT_EACH).map_err(|e| RuntimeError::Failed {
        what: format!("cannot send Stop to {}: {e}", link.describe()),
    })?;
    let waited_ms = out.waited.as_secs_f64() * 1e3;
    let link = link.describe();
    match out.confirmation {
        Some(StopConfirmation::Acked(AckResult::Accepted)) => {
            Ok(Stopped::Acked { link, waited_ms })
        }
        Some(StopConfirmation::LatchedInSample) => Ok(Stopped::LatchedInSample { link, waited_ms }),
        Some(StopConfirmation::Acked(other)) => Err(RuntimeError::Failed {
            what: format!("{link}: glove answered Stop with {other:?}: it may not be vented"),
        }),
        None => Err(RuntimeError::Failed {
            what: format!(
                "no answer from {link} to {} Stop frames over {waited_ms:.0} ms: the glove may NOT be vented (is it connected and powered?)",
                out.sent
            ),
        }),
    }
}

/// Asks the running host that owns `device` to stop its glove.
fn through_host(device: &str, r: &exoglove_server::RunInfo) -> Result<Stopped> {
    let answer = post(&r.url, "/api/stop", &r.token, HOST_TIMEOUT).map_err(|e| {
        RuntimeError::Failed {
            what: format!(
                "{device} is owned by exoglove run (pid {}) but its control endpoint did not answer: {e}; the glove may NOT be vented",
                r.pid
            ),
        }
    })?;
    if answer.status == 200 && answer.body["ok"] == true {
        let detail = answer.body["detail"].as_str().unwrap_or("stopped");
        return Ok(Stopped::ThroughHost {
            pid: r.pid,
            detail: detail.to_owned(),
        });
    }
    let why = answer.body["error"]
        .as_str()
        .map_or_else(|| format!("HTTP {}", answer.status), str::to_owned);
    Err(RuntimeError::Failed {
        what: format!(
            "{device} (through exoglove run, pid {}): Stop not confirmed: {why}",
            r.pid
        ),
    })
}

/// An HTTP answer: status code and JSON body (`null` if it is not JSON).
#[derive(Debug)]
struct Answer {
    status: u16,
    body: serde_json::Value,
}

/// `POST {base}{path}` with `X-Exoglove-Token: token` and body `{}`;
/// `base` must be `http://HOST:PORT`. The error is worded for the user.
///
/// Hand-written over `std::net::TcpStream` rather than an HTTP crate: one
/// POST without a body to 127.0.0.1, `Connection: close`, the answer read to
/// its end; a client crate (and its TLS and async stacks) would be the
/// largest dependency of the binary for twenty lines.
fn post(base: &str, path: &str, token: &str, timeout: Duration) -> Result<Answer, String> {
    let host = base
        .strip_prefix("http://")
        .map(|h| h.trim_end_matches('/'))
        .ok_or_else(|| format!("{base}: not an http:// URL"))?;
    let addr = host
        .to_socket_addrs()
        .map_err(|e| format!("{base}: bad address: {e}"))?
        .next()
        .ok_or_else(|| format!("{base}: no address"))?;
    let mut s = TcpStream::connect_timeout(&addr, timeout)
        .map_err(|e| format!("cannot connect to {base}: {e}"))?;
    let io = |e: std::io::Error| format!("{base}{path}: {e}");
    s.set_read_timeout(Some(timeout)).map_err(io)?;
    s.set_write_timeout(Some(timeout)).map_err(io)?;
    write!(
        s,
        "POST {path} HTTP/1.1\r\nHost: {host}\r\nX-Exoglove-Token: {token}\r\nContent-Type: application/json\r\nContent-Length: 2\r\nConnection: close\r\n\r\n{{}}"
    )
    .map_err(io)?;
    let mut raw = Vec::new();
    s.read_to_end(&mut raw)
        .map_err(|e| format!("no answer from {base}{path}: {e}"))?;
    let text = String::from_utf8_lossy(&raw);
    let Some((head, body)) = text.split_once("\r\n\r\n") else {
        return Err(format!("{base}{path}: malformed answer"));
    };
    let status = head
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .ok_or_else(|| format!("{base}{path}: malformed status line"))?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chunked_body_is_joined() {
        assert_eq!(dechunk("4\r\n{\"a\"\r\n3\r\n:1}\r\n0\r\n\r\n"), "{\"a\":1}");
        assert_eq!(dechunk("zz\r\n"), "");
    }

    #[test]
    fn the_simulator_is_not_stopped_from_outside() {
        let e = stop_glove("sim").unwrap_err();
        assert!(e.to_string().contains("in-process simulator"), "{e}");
        assert!(!e.is_failure());
    }
}
