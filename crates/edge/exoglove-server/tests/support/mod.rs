//! Talking to a test server over real loopback sockets, for the server's
//! integration tests (`mod support;` in each): one HTTP/1.1 exchange, the
//! headers of a request that passes every check, a WebSocket client, and
//! the stillness thresholds the test controls announce.
//!
//! Each test file uses part of it.
#![allow(dead_code, reason = "each test file uses part of the shared support")]

use exoglove_publish::StillnessMsg;
use exoglove_server::Token;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

/// One HTTP/1.1 exchange with the given extra header lines (each ending in
/// `\r\n`); returns (status code, head, body).
pub fn http(
    addr: SocketAddr,
    method: &str,
    path: &str,
    headers: &str,
    body: &str,
) -> (u16, String, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let req = format!(
        "{method} {path} HTTP/1.1\r\n{headers}Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    s.write_all(req.as_bytes()).unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    let (head, body) = out.split_once("\r\n\r\n").unwrap();
    let code = head.split(' ').nth(1).unwrap().parse().unwrap();
    (code, head.to_owned(), body.to_owned())
}

/// [`http`] without the head: (status code, body).
pub fn raw(addr: SocketAddr, method: &str, path: &str, headers: &str, body: &str) -> (u16, String) {
    let (code, _, body) = http(addr, method, path, headers, body);
    (code, body)
}

/// The header lines of a request that passes every check of a server on
/// `addr` with `token`: its Host, a JSON body, the token.
pub fn good(addr: SocketAddr, token: &Token) -> String {
    format!(
        "Host: {addr}\r\nContent-Type: application/json\r\nX-Exoglove-Token: {}\r\n",
        token.as_hex()
    )
}

/// A WebSocket client of the dashboard's stream.
pub type Ws = tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>;

/// A client of `ws://ADDR/wsQUERY` (reads time out after 10 s), or why
/// the server refused it.
pub fn try_ws(addr: SocketAddr, query: &str) -> Result<Ws, tungstenite::Error> {
    let (socket, _) = tungstenite::connect(format!("ws://{addr}/ws{query}"))?;
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = socket.get_ref() {
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    }
    Ok(socket)
}

/// [`try_ws`], which must succeed.
pub fn ws(addr: SocketAddr, query: &str) -> Ws {
    try_ws(addr, query).unwrap()
}

/// The next text message, parsed as JSON (pings and pongs skipped; any
/// other message is a failure).
pub fn next_json<T: serde::de::DeserializeOwned>(socket: &mut Ws) -> T {
    loop {
        match socket.read().unwrap() {
            tungstenite::Message::Text(t) => return serde_json::from_str(t.as_str()).unwrap(),
            tungstenite::Message::Ping(_) | tungstenite::Message::Pong(_) => {}
            other => panic!("unexpected {other:?}"),
        }
    }
}

/// The stillness thresholds of the test controls (the pipeline's defaults).
pub fn stillness() -> StillnessMsg {
    StillnessMsg {
        window_ms: 150.0,
        sd_max_deg: 0.2,
        min_settle_ms: 300.0,
    }
}
