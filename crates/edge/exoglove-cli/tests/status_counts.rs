//! A flood of datagrams without the token is dropped cheaply and counted:
//! the stream's `status` says how many (`haptics.dropped_unauthenticated`).

mod support;

use std::net::UdpSocket;
use std::process::Stdio;
use std::time::{Duration, Instant};
use support::{Kill, command, free_udp_addr, stderr_lines, udp_receiver};

#[test]
fn a_junk_flood_is_dropped_and_counted_in_status() {
    let (rx, out) = udp_receiver(Duration::from_millis(200));
    let haptics_in = free_udp_addr();
    let mut child = command()
        .args(["run", "--device", "sim", "--no-web", "--force-feedback"])
        .args([
            "--haptics-in",
            &haptics_in,
            "--udp-out",
            &out,
            "--duration",
            "30",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let lines = stderr_lines(&mut child);
    let _run = Kill(child);
    // The force loop takes commands once the glove streams.
    lines.wait_for(
        Duration::from_secs(120),
        Duration::from_millis(50),
        "the glove connected",
        |l| l.starts_with("device: connected"),
    );
    let junk = UdpSocket::bind("127.0.0.1:0").unwrap();
    let datagram = "{\"junk\":1}\n".repeat(64);
    let deadline = Instant::now() + Duration::from_secs(90);
    let mut buf = vec![0u8; 65536];
    loop {
        for _ in 0..50 {
            let _ = junk.send_to(datagram.as_bytes(), &haptics_in);
        }
        // Statuses come about once a second; read what has arrived.
        let mut counted = None;
        while let Ok(n) = rx.recv(&mut buf) {
            for line in String::from_utf8_lossy(&buf[..n]).lines() {
                if let Ok(v) = serde_json::from_str::<serde_json::Value>(line)
                    && v["type"] == "status"
                    && let Some(d) = v["haptics"]["dropped_unauthenticated"].as_u64()
                {
                    assert_eq!(v["haptics"]["accepted"], 0, "{v}");
                    counted = Some(d);
                }
            }
        }
        if counted.is_some_and(|d| d > 0) {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "no status counted the flood (last count {counted:?})"
        );
    }
}
