//! A flood of datagrams without the token, on real loopback UDP, does not
//! cost the holder its commands: its force never lapses, counted in device
//! time (the time the test gives the hub), and the dropped junk is counted.

use exoglove_core::JointName;
use exoglove_force::ClientForce;
use exoglove_haptics::{Haptics, JointInfo};
use exoglove_live::haptics::{HapticsHub, HapticsListener, Wire};
use serde_json::Value;
use std::net::UdpSocket;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

const TOKEN: &str = "9f1c2a7be04d4c31a8e25b6f0d3c7e19";

fn hub() -> HapticsHub {
    let hub = HapticsHub::default();
    let joints = ["index.mp", "index.pip"]
        .iter()
        .map(|n| JointInfo {
            name: JointName::parse(n).unwrap(),
            max_force_n: 12.0,
            max_torque_nmm: 300.0,
        })
        .collect();
    hub.install(Haptics::new(joints, Some(TOKEN.into())));
    hub
}

/// 64 junk lines: not JSON, no token, a wrong token, a claim without one.
fn junk() -> Vec<u8> {
    let lines = [
        "garbage garbage garbage",
        r#"{"op":"force","joint":"index.pip","force_n":0,"token":"00000000000000000000000000000000"}"#,
        r#"{"op":"release"}"#,
        r#"{"op":"claim","client":"intruder"}"#,
        r#"{"op":"force","joint":"index.pip","force_n":0,"force_n":12}"#,
        r#"{"op":"brake","joint":"index.pip","lock":false,"#,
        "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[",
        r#"{"op":"scene_add","object":{"name":"x","shape":"sphere","center_mm":[0,0,0],"radius_mm":1e9}}"#,
    ];
    let mut out = Vec::new();
    for i in 0..64 {
        out.extend_from_slice(lines[i % lines.len()].as_bytes());
        out.push(b'\n');
    }
    out
}

fn force_n(hub: &HapticsHub) -> Option<f64> {
    hub.with(|h| match h.overrides()[1].force {
        Some(ClientForce::Newtons(n)) => Some(n),
        _ => None,
    })
    .flatten()
}

/// Waits (generously) for the answer to message `id`; `None`: it never came
/// (the datagram was lost) or came too late.
fn answer(s: &UdpSocket, id: u64, deadline: Duration) -> Option<Value> {
    let end = Instant::now() + deadline;
    let mut buf = vec![0u8; 65_536];
    while Instant::now() < end {
        let Ok(n) = s.recv(&mut buf) else { continue };
        for line in String::from_utf8_lossy(&buf[..n]).lines() {
            let v: Value = serde_json::from_str(line).unwrap();
            if v["ack"] == id {
                return Some(v);
            }
        }
    }
    None
}

#[test]
fn a_flood_without_the_token_never_lapses_the_holders_force() {
    let hub = hub();
    let l = HapticsListener::bind("127.0.0.1:0".parse().unwrap(), Wire::JsonLines, hub.clone())
        .unwrap();
    let holder = UdpSocket::bind("127.0.0.1:0").unwrap();
    holder.connect(l.local_addr()).unwrap();
    holder
        .set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();

    // Device time: 1 s in, then a 60 Hz application renewing a 100 ms lease.
    let tick_us = 16_667u64;
    let mut now_us = 1_000_000u64;
    hub.set_time(now_us);
    let claim = format!(r#"{{"op":"claim","client":"holder","token":"{TOKEN}","id":0}}"#);
    holder.send(claim.as_bytes()).unwrap();
    let a = answer(&holder, 0, Duration::from_secs(20)).expect("the claim is answered");
    assert_eq!(a["ok"], true, "{a}");

    // Another local process without the token floods junk (bursts, as fast
    // as the loop goes) until the holder is done, and at most 60 s.
    let stop = Arc::new(AtomicBool::new(false));
    let sent = Arc::new(AtomicU64::new(0));
    let flood = {
        let (stop, sent, to) = (Arc::clone(&stop), Arc::clone(&sent), l.local_addr());
        std::thread::spawn(move || {
            let s = UdpSocket::bind("127.0.0.1:0").unwrap();
            let junk = junk();
            let start = Instant::now();
            while (!stop.load(Ordering::Relaxed) || sent.load(Ordering::Relaxed) < 64)
                && start.elapsed() < Duration::from_secs(60)
            {
                for _ in 0..8 {
                    if s.send_to(&junk, to).is_ok() {
                        sent.fetch_add(1, Ordering::Relaxed);
                    }
                }
                std::thread::sleep(Duration::from_micros(500));
            }
        })
    };

    // 3 s of device time at 60 Hz: each tick the holder renews 3 N for
    // 100 ms; the device time then advances one tick, whether or not the
    // renewal got through, and the force must still be there.
    let mut lost = Vec::new();
    let mut lapsed = Vec::new();
    for tick in 1..=180u64 {
        let renew = format!(
            r#"{{"op":"force","joint":"index.pip","force_n":3,"ttl_ms":100,"token":"{TOKEN}","id":{tick}}}"#
        );
        holder.send(renew.as_bytes()).unwrap();
        match answer(&holder, tick, Duration::from_secs(2)) {
            Some(a) if a["ok"] == true => {}
            other => lost.push((tick, other)),
        }
        now_us += tick_us;
        hub.set_time(now_us);
        if force_n(&hub) != Some(3.0) {
            lapsed.push(tick);
        }
    }
    stop.store(true, Ordering::Relaxed);
    flood.join().unwrap();

    assert!(
        lapsed.is_empty(),
        "the holder's force lapsed at device ticks {lapsed:?}; renewals lost or refused: {lost:?}"
    );
    assert!(hub.holder().unwrap().starts_with("holder (udp 127.0.0.1:"));
    let c = hub.counters().unwrap();
    let junk_lines = sent.load(Ordering::Relaxed) * 64;
    assert!(
        c.dropped_unauthenticated > 0,
        "{junk_lines} junk lines sent, none dropped: {c:?}"
    );
    assert!(
        c.dropped_unauthenticated + c.refused <= junk_lines + 1,
        "every junk line is counted at most once: {c:?} of {junk_lines}"
    );
    // Nothing the flood sent was accepted: the claim and the renewals only.
    assert!(
        (1 + 180 - lost.len() as u64..=181).contains(&c.accepted),
        "{c:?}"
    );
}

#[test]
fn a_source_without_the_token_is_still_answered_within_its_budget() {
    let hub = hub();
    hub.set_time(1_000);
    let l = HapticsListener::bind("127.0.0.1:0".parse().unwrap(), Wire::JsonLines, hub.clone())
        .unwrap();
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.connect(l.local_addr()).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    s.send(b"not json\n{\"op\":\"release\",\"id\":4}\n")
        .unwrap();
    let mut buf = vec![0u8; 65_536];
    let n = s.recv(&mut buf).unwrap();
    let a: Vec<Value> = String::from_utf8_lossy(&buf[..n])
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(a.len(), 2, "{a:?}");
    assert_eq!(a[0]["code"], "bad_json");
    assert_eq!(a[1]["code"], "bad_token");
    assert_eq!(a[1]["ack"], 4);
    let c = hub.counters().unwrap();
    assert_eq!(
        (c.refused, c.refused_bad_token, c.dropped_unauthenticated),
        (2, 1, 0)
    );
}
