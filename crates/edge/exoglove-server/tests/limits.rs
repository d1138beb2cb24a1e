//! Bounded work per request and per client, over real loopback sockets.

mod support;

use exoglove_publish::message::sample_json;
use exoglove_publish::{HelloMsg, SampleMsg, StillnessMsg};
use exoglove_server::request::{
    MAX_BODY_BYTES, MAX_POSTURES_PER_JOINT, MAX_SAMPLES_PER_POSTURE, MAX_WS_CLIENTS,
};
use exoglove_server::{
    CalibrateRequest, CalibrateResponse, Cancel, Control, Hub, ServeConfig, ServerHandle, Token,
    serve,
};
use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use support::{Ws, try_ws};

/// A calibration that works joint by joint until cancelled or released.
#[derive(Default)]
struct Slow {
    log: Mutex<Vec<String>>,
    release: std::sync::atomic::AtomicBool,
}

impl Control for Slow {
    fn calibrate(&self, _: CalibrateRequest) -> Result<CalibrateResponse, String> {
        Err("use calibrate_cancellable".into())
    }
    fn calibrate_cancellable(
        &self,
        request: CalibrateRequest,
        cancel: &Cancel,
    ) -> Result<CalibrateResponse, String> {
        for joint in request.joints.keys() {
            if cancel.is_cancelled() {
                self.log
                    .lock()
                    .unwrap()
                    .push(format!("stopped before {joint}"));
                return Err("cancelled".into());
            }
            self.log.lock().unwrap().push(format!("solving {joint}"));
            // Generous: the test releases or cancels long before.
            let until = Instant::now() + Duration::from_secs(30);
            while !cancel.is_cancelled()
                && !self.release.load(std::sync::atomic::Ordering::Relaxed)
                && Instant::now() < until
            {
                std::thread::sleep(Duration::from_millis(2));
            }
        }
        self.log.lock().unwrap().push("done".into());
        Ok(CalibrateResponse {
            joints: BTreeMap::new(),
        })
    }
    fn save_profile(&self, _: &str) -> Result<String, String> {
        Err("no".into())
    }
    fn sim_place(&self, _: f64) -> Result<(), String> {
        Err("no".into())
    }
    fn stillness(&self) -> StillnessMsg {
        support::stillness()
    }
}

fn token() -> Token {
    Token::from_bytes([0x11; 16])
}

fn start(hub: Hub, control: Arc<dyn Control>) -> ServerHandle {
    let config = ServeConfig::new("127.0.0.1:0".parse().unwrap(), token(), "test").run_dir(None);
    serve(config, hub, control).unwrap()
}

fn send_post(addr: SocketAddr, path: &str, body: &str) -> TcpStream {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    let head = format!(
        "POST {path} HTTP/1.1\r\n{}Content-Length: {}\r\nConnection: close\r\n\r\n",
        support::good(addr, &token()),
        body.len()
    );
    s.write_all(head.as_bytes()).unwrap();
    // The server may answer (413) and close before the whole body is sent.
    let _ = s.write_all(body.as_bytes());
    s
}

fn answer(mut s: TcpStream) -> (u16, String) {
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    let out = String::from_utf8_lossy(&out).into_owned();
    let (head, body) = out.split_once("\r\n\r\n").unwrap_or((&out, ""));
    let code = head
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    (code, body.to_owned())
}

fn post(addr: SocketAddr, path: &str, body: &str) -> (u16, String) {
    answer(send_post(addr, path, body))
}

fn calibration(joints: &[&str], postures: usize, samples: usize) -> String {
    let posture = format!(
        r#"{{"theta_deg":30,"alpha_deg":[{}]}}"#,
        vec!["58.3"; samples].join(",")
    );
    let list = vec![posture; postures].join(",");
    let joints: Vec<String> = joints
        .iter()
        .map(|j| format!(r#""{j}":[{list}]"#))
        .collect();
    format!(r#"{{"joints":{{{}}}}}"#, joints.join(","))
}

fn sample(seq: u32) -> SampleMsg {
    SampleMsg {
        session: 1,
        seq,
        device_time_us: u64::from(seq) * 1000,
        capture_ns: 1,
        publish_ns: 2,
        joints: BTreeMap::new(),
        forces_n: vec![],
        force: None,
    }
}

#[test]
fn the_forty_thousand_posture_request_is_refused_at_once_and_the_stream_keeps_every_sample() {
    let hub = Hub::new();
    let control = Arc::new(Slow::default());
    let server = start(hub.clone(), control.clone());
    let addr = server.local_addr();
    let mut client = try_ws(addr, "").unwrap();
    // The client's subscription starts on the server's side after the
    // upgrade: warm-up samples (seq WARM) go out until the client has one,
    // so the measured stream below starts after it is subscribed.
    const WARM: u32 = 1_000_000;
    let warmed = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let warm_up = {
        let (hub, warmed) = (hub.clone(), warmed.clone());
        std::thread::spawn(move || {
            while !warmed.load(std::sync::atomic::Ordering::Relaxed) {
                hub.publish_json(sample_json(&sample(WARM)).into());
                std::thread::sleep(Duration::from_millis(5));
            }
        })
    };
    loop {
        if let tungstenite::Message::Text(t) = client.read().unwrap() {
            let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
            if v["type"] == "sample" {
                break;
            }
        }
    }
    warmed.store(true, std::sync::atomic::Ordering::Relaxed);
    warm_up.join().unwrap();
    // The synthetic pipeline: 3000 samples at about 1 kHz on its own thread.
    let publisher = {
        let hub = hub.clone();
        std::thread::spawn(move || {
            for seq in 0..3000 {
                hub.publish_json(sample_json(&sample(seq)).into());
                std::thread::sleep(Duration::from_micros(500));
            }
        })
    };
    // The request of the report: 40 000 postures, about 2 MB.
    let big = calibration(&["index.pip"], 40_000, 3);
    assert!(big.len() > 1_000_000, "{}", big.len());
    let t = Instant::now();
    let (code, body) = post(addr, "/api/calibrate", &big);
    let refused_in = t.elapsed();
    assert_eq!(code, 413, "{body}");
    assert!(body.contains(&MAX_BODY_BYTES.to_string()), "{body}");
    // Generous: it kept a core busy for minutes before the limit.
    assert!(refused_in < Duration::from_secs(10), "{refused_in:?}");
    // Under the body limit but over the caps: 422 naming the cap and the joint.
    let (code, body) = post(
        addr,
        "/api/calibrate",
        &calibration(&["index.pip"], MAX_POSTURES_PER_JOINT + 1, 1),
    );
    assert_eq!(code, 422, "{body}");
    assert!(
        body.contains("index.pip") && body.contains(&MAX_POSTURES_PER_JOINT.to_string()),
        "{body}"
    );
    let (code, body) = post(
        addr,
        "/api/calibrate",
        &calibration(&["index.mcp"], 1, MAX_SAMPLES_PER_POSTURE + 1),
    );
    assert_eq!(code, 422, "{body}");
    assert!(
        body.contains("index.mcp") && body.contains(&MAX_SAMPLES_PER_POSTURE.to_string()),
        "{body}"
    );
    assert!(control.log.lock().unwrap().is_empty(), "no work was done");
    publisher.join().unwrap();
    // Every sample reached the client, in order, none skipped.
    let mut next = 0u32;
    while next < 3000 {
        if let tungstenite::Message::Text(t) = client.read().unwrap() {
            let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
            if v["type"] == "sample" && v["seq"] != WARM {
                assert_eq!(v["seq"], next, "a gap in the stream");
                next += 1;
            }
        }
    }
    assert_eq!(hub.lagged_messages(), 0);
}

#[test]
fn a_chunked_body_over_the_limit_is_refused_too() {
    let server = start(Hub::new(), Arc::new(Slow::default()));
    let addr = server.local_addr();
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    let head = format!(
        "POST /api/calibrate HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\nX-Exoglove-Token: {}\r\nTransfer-Encoding: chunked\r\nConnection: close\r\n\r\n",
        token().as_hex()
    );
    s.write_all(head.as_bytes()).unwrap();
    let chunk = vec![b' '; 64 * 1024];
    for _ in 0..8 {
        if s.write_all(format!("{:x}\r\n", chunk.len()).as_bytes())
            .is_err()
            || s.write_all(&chunk).is_err()
            || s.write_all(b"\r\n").is_err()
        {
            break;
        }
    }
    let _ = s.write_all(b"0\r\n\r\n");
    let (code, body) = answer(s);
    assert_eq!(code, 413, "{body}");
    assert!(body.contains(&MAX_BODY_BYTES.to_string()), "{body}");
}

#[test]
fn one_calibration_at_a_time_and_a_client_that_leaves_cancels_its_own() {
    let control = Arc::new(Slow::default());
    let server = start(Hub::new(), control.clone());
    let addr = server.local_addr();
    let body = calibration(&["a.j1", "b.j2", "c.j3"], 2, 2);
    let first = send_post(addr, "/api/calibrate", &body);
    let deadline = Instant::now() + Duration::from_secs(20);
    while control.log.lock().unwrap().is_empty() {
        assert!(Instant::now() < deadline, "the calibration never started");
        std::thread::sleep(Duration::from_millis(5));
    }
    // A second one while the first solves: 429.
    let (code, msg) = post(addr, "/api/calibrate", &body);
    assert_eq!(code, 429, "{msg}");
    // The first client goes away: the work stops at the next joint.
    first.shutdown(std::net::Shutdown::Both).unwrap();
    drop(first);
    let expected = ["solving a.j1", "stopped before b.j2"];
    while *control.log.lock().unwrap() != expected {
        assert!(
            Instant::now() < deadline,
            "not cancelled: {:?}",
            control.log.lock().unwrap()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    // The slot is free again once the work stopped.
    control
        .release
        .store(true, std::sync::atomic::Ordering::Relaxed);
    let mut code = 0;
    while code != 200 {
        assert!(
            Instant::now() < deadline,
            "the slot never came back: {code}"
        );
        code = post(addr, "/api/calibrate", &body).0;
    }
    assert_eq!(control.log.lock().unwrap().last().unwrap(), "done");
}

#[test]
fn max_rate_hz_out_of_range_is_a_400_naming_it() {
    let server = start(Hub::new(), Arc::new(Slow::default()));
    let addr = server.local_addr();
    for bad in ["1e-300", "0", "-1", "NaN", "inf", "1e5", "10000.5", "abc"] {
        match try_ws(addr, &format!("?max_rate_hz={bad}")) {
            Err(tungstenite::Error::Http(resp)) => {
                assert_eq!(resp.status(), 400, "{bad}");
                let body = String::from_utf8_lossy(resp.body().as_deref().unwrap_or_default())
                    .into_owned();
                assert!(body.contains("max_rate_hz"), "{bad}: {body}");
            }
            other => panic!("{bad}: {other:?}"),
        }
    }
    for ok in ["10000", "0.001", "120"] {
        try_ws(addr, &format!("?max_rate_hz={ok}")).unwrap();
    }
    // The server is still up and serving.
    try_ws(addr, "").unwrap();
}

#[test]
fn websocket_clients_are_capped() {
    let server = start(Hub::new(), Arc::new(Slow::default()));
    let addr = server.local_addr();
    let clients: Vec<Ws> = (0..MAX_WS_CLIENTS)
        .map(|_| try_ws(addr, "").unwrap())
        .collect();
    match try_ws(addr, "") {
        Err(tungstenite::Error::Http(resp)) => assert_eq!(resp.status(), 503),
        other => panic!("{other:?}"),
    }
    // One leaves: a place is free again.
    drop(clients);
    let deadline = Instant::now() + Duration::from_secs(20);
    while try_ws(addr, "").is_err() {
        assert!(Instant::now() < deadline, "the slots never came back");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_large_client_frame_closes_that_client_before_it_is_buffered() {
    let server = start(Hub::new(), Arc::new(Slow::default()));
    let addr = server.local_addr();
    let mut client = try_ws(addr, "").unwrap();
    // A masked binary frame header announcing 15 MB, then a little of it.
    let stream = match client.get_mut() {
        tungstenite::stream::MaybeTlsStream::Plain(s) => s,
        _ => unreachable!(),
    };
    let len: u64 = 15 * 1024 * 1024;
    let mut frame = vec![0x82, 0x80 | 127];
    frame.extend_from_slice(&len.to_be_bytes());
    frame.extend_from_slice(&[1, 2, 3, 4]);
    frame.extend_from_slice(&[0u8; 4096]);
    stream.write_all(&frame).unwrap();
    // The server drops the connection (after a close frame, or not).
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut buf = [0u8; 65536];
    loop {
        assert!(Instant::now() < deadline, "the connection stayed open");
        match stream.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(_) => {}
        }
    }
}

#[test]
fn a_body_that_repeats_a_key_is_a_400_naming_it_like_bad_json() {
    let control = Arc::new(Slow::default());
    let server = start(Hub::new(), control.clone());
    let addr = server.local_addr();
    for (path, body, key) in [
        ("/api/force/pause", r#"{"for_s":0,"for_s":30}"#, "for_s"),
        ("/api/profile", r#"{"user":"ada","user":"bob"}"#, "user"),
        (
            "/api/calibrate",
            r#"{"joints":{"a.j1":[{"theta_deg":0,"alpha_deg":[1]}],"a.j1":[]}}"#,
            "a.j1",
        ),
        ("/api/rearm", r#"{"x":1,"x":1}"#, "x"),
    ] {
        let (code, answer) = post(addr, path, body);
        assert_eq!(code, 400, "{path} {body}: {answer}");
        let v: serde_json::Value = serde_json::from_str(&answer).unwrap();
        let message = v["error"].as_str().unwrap();
        assert!(
            message.contains(&format!("duplicate key \"{key}\"")),
            "{path}: {message}"
        );
        // Bad JSON: the same status and shape.
        let (code, answer) = post(addr, path, "{\"x\":");
        assert_eq!(code, 400, "{path}: {answer}");
        let v: serde_json::Value = serde_json::from_str(&answer).unwrap();
        assert!(v["error"].is_string(), "{answer}");
    }
    assert!(control.log.lock().unwrap().is_empty(), "no work was done");
}

fn hello() -> HelloMsg {
    HelloMsg {
        schema_version: 1,
        software_version: "test".into(),
        device_id: None,
        firmware: None,
        joints: vec![],
        phalanx_mm: BTreeMap::new(),
        handedness: None,
    }
}

/// Makes `client` hold a half-sent frame: the head of a masked text frame
/// of 1000 bytes (under the message cap) and 10 of them, the rest never.
fn hold_half_a_frame(client: &mut Ws) {
    let tungstenite::stream::MaybeTlsStream::Plain(s) = client.get_mut() else {
        unreachable!()
    };
    let mut frame = vec![0x81, 0x80 | 126];
    frame.extend_from_slice(&1000u16.to_be_bytes());
    frame.extend_from_slice(&[1, 2, 3, 4]);
    frame.extend_from_slice(&[b'x'; 10]);
    s.write_all(&frame).unwrap();
}

/// Reads `client` until the server closes it (a close frame, the end of
/// the stream or an error), failing after `deadline`.
fn until_closed(client: &mut Ws, deadline: Instant) {
    loop {
        assert!(Instant::now() < deadline, "the client was never closed");
        match client.read() {
            Ok(tungstenite::Message::Close(_)) | Err(_) => return,
            Ok(_) => {}
        }
    }
}

#[test]
fn clients_that_never_read_lose_their_slots_and_a_new_page_gets_its_hello() {
    let hub = Hub::new();
    hub.set_hello(hello());
    let server = start(hub.clone(), Arc::new(Slow::default()));
    let addr = server.local_addr();
    // Every slot: clients that never read, two of them holding a half-sent
    // frame, and a few more that never read (refused, as the slots are taken).
    let mut idle: Vec<Ws> = (0..MAX_WS_CLIENTS)
        .map(|_| try_ws(addr, "").unwrap())
        .collect();
    for client in idle.iter_mut().rev().take(2) {
        hold_half_a_frame(client);
    }
    idle.extend((0..4).filter_map(|_| try_ws(addr, "").ok()));
    // A new page (which retries, as the dashboard does) still connects and
    // gets its hello.
    let deadline = Instant::now() + Duration::from_secs(120);
    let mut page = loop {
        match try_ws(addr, "") {
            Ok(page) => break page,
            Err(tungstenite::Error::Http(resp)) => assert_eq!(resp.status(), 503),
            Err(e) => panic!("{e:?}"),
        }
        assert!(Instant::now() < deadline, "no slot for a new page");
        std::thread::sleep(Duration::from_millis(50));
    };
    let first: serde_json::Value = support::next_json(&mut page);
    assert_eq!(first["type"], "hello", "{first}");
    // The page reads on (answering the server's pings while slots are
    // scarce; once they are not, it may be sent nothing for a while); every
    // client that does not read is closed and its slot freed.
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = page.get_ref() {
        s.set_read_timeout(Some(Duration::from_millis(500)))
            .unwrap();
    }
    while hub.clients() > 1 {
        assert!(
            Instant::now() < deadline,
            "{} clients still hold their slots",
            hub.clients()
        );
        match page.read() {
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(e) => panic!("the page was closed: {e}"),
        }
    }
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = page.get_ref() {
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    }
    for client in &mut idle {
        until_closed(client, deadline);
    }
    // The slots are free for others, and the page is still served.
    let mut other = loop {
        if let Ok(c) = try_ws(addr, "") {
            break c;
        }
        assert!(Instant::now() < deadline, "the slots never came back");
        std::thread::sleep(Duration::from_millis(20));
    };
    let first: serde_json::Value = support::next_json(&mut other);
    assert_eq!(first["type"], "hello", "{first}");
    hub.publish_json(sample_json(&sample(7)).into());
    loop {
        let v: serde_json::Value = support::next_json(&mut page);
        if v["type"] == "sample" {
            assert_eq!(v["seq"], 7);
            break;
        }
    }
}

#[test]
fn a_client_that_sends_but_never_reads_is_closed_once_its_queue_stays_full() {
    let hub = Hub::new();
    hub.set_hello(hello());
    let server = start(hub.clone(), Arc::new(Slow::default()));
    let addr = server.local_addr();
    let mut client = try_ws(addr, "").unwrap();
    // Large samples, streamed until the client is gone.
    let done = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let publisher = {
        let (hub, done) = (hub.clone(), done.clone());
        std::thread::spawn(move || {
            let mut big = sample(0);
            big.forces_n = vec![1.25; 2000];
            let json: Arc<str> = sample_json(&big).into();
            while !done.load(std::sync::atomic::Ordering::Relaxed) {
                hub.publish_json(json.clone());
                std::thread::sleep(Duration::from_millis(1));
            }
        })
    };
    // The client keeps sending (unsolicited pongs, as if it answered every
    // ping) and reads nothing: what the server sends it piles up.
    let deadline = Instant::now() + Duration::from_secs(120);
    while hub.clients() > 0 {
        assert!(Instant::now() < deadline, "the client was never closed");
        let _ = client.send(tungstenite::Message::Pong(Default::default()));
        std::thread::sleep(Duration::from_millis(200));
    }
    done.store(true, std::sync::atomic::Ordering::Relaxed);
    publisher.join().unwrap();
    until_closed(&mut client, deadline);
    // Its slot is free: a new client gets its hello.
    let mut other = try_ws(addr, "").unwrap();
    let first: serde_json::Value = support::next_json(&mut other);
    assert_eq!(first["type"], "hello", "{first}");
}
