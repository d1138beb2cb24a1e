//! Shared helpers of the publishers' integration tests (`mod support;` in
//! each): a loopback receiver of the datagram streams.
#![allow(dead_code, reason = "each test file uses part of the shared support")]

use std::net::UdpSocket;
use std::time::Duration;

/// A UDP socket on a free loopback port (reads time out after 5 s) and its
/// address, for a publisher to send to.
pub fn listener() -> (UdpSocket, String) {
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    rx.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let addr = rx.local_addr().unwrap().to_string();
    (rx, addr)
}
