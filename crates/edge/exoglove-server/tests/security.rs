//! Who may drive the server, over real loopback sockets: the Host
//! allow-list, the Origin check, the run's token, the run file.

mod support;

use exoglove_publish::StillnessMsg;
use exoglove_server::{
    CalibrateRequest, CalibrateResponse, Control, Hub, ServeConfig, ServerHandle, Token, serve,
};
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use support::{good, raw};

#[derive(Default)]
struct Recorder {
    calls: Mutex<Vec<String>>,
}

impl Control for Recorder {
    fn calibrate(&self, request: CalibrateRequest) -> Result<CalibrateResponse, String> {
        self.calls.lock().unwrap().push("calibrate".into());
        let _ = request;
        Ok(CalibrateResponse {
            joints: Default::default(),
        })
    }
    fn save_profile(&self, user: &str) -> Result<String, String> {
        self.calls.lock().unwrap().push(format!("save {user}"));
        Ok("/p.json".into())
    }
    fn sim_place(&self, _: f64) -> Result<(), String> {
        self.calls.lock().unwrap().push("place".into());
        Ok(())
    }
    fn sim_release(&self) -> Result<(), String> {
        self.calls.lock().unwrap().push("release".into());
        Ok(())
    }
    fn pause_force_feedback(&self, _: f64) -> Result<(), String> {
        self.calls.lock().unwrap().push("pause".into());
        Ok(())
    }
    fn stillness(&self) -> StillnessMsg {
        support::stillness()
    }
}

fn token() -> Token {
    Token::from_bytes([0xc3; 16])
}

fn start() -> (ServerHandle, Arc<Recorder>) {
    let control = Arc::new(Recorder::default());
    let config = ServeConfig::new("127.0.0.1:0".parse().unwrap(), token(), "test").run_dir(None);
    (serve(config, Hub::new(), control.clone()).unwrap(), control)
}

/// Every route, with a body its POST would accept.
const POSTS: &[(&str, &str)] = &[
    (
        "/api/calibrate",
        r#"{"joints":{"index.pip":[{"theta_deg":0,"alpha_deg":[34.4]}]}}"#,
    ),
    ("/api/profile", r#"{"user":"ada"}"#),
    ("/api/sim/place", r#"{"block_deg":30}"#),
    ("/api/sim/release", "{}"),
    ("/api/force/pause", r#"{"for_s":0}"#),
];

const GETS: &[&str] = &[
    "/",
    "/index.html",
    "/app.js",
    "/js/connection.js",
    "/js/hand.js",
    "/js/design.js",
    "/js/force.js",
    "/js/wizard.js",
    "/js/main.js",
    "/style.css",
    "/favicon.svg",
    "/api/info",
    "/nope",
];

const WS_UPGRADE: &str = "Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n";

/// The head of the answer to a WebSocket upgrade with these headers.
fn ws_head(addr: SocketAddr, headers: &str) -> String {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let req = format!("GET /ws HTTP/1.1\r\n{headers}{WS_UPGRADE}\r\n");
    s.write_all(req.as_bytes()).unwrap();
    let mut buf = [0u8; 1024];
    let n = s.read(&mut buf).unwrap();
    String::from_utf8_lossy(&buf[..n]).into_owned()
}

#[test]
fn a_foreign_host_is_refused_on_every_route() {
    let (server, control) = start();
    let addr = server.local_addr();
    let port = addr.port();
    // A page on a site rebound to 127.0.0.1 sends its own name, and its own
    // origin with it: both match each other, neither is this server.
    for host in [
        format!("evil.example:{port}"),
        format!("127.0.0.1.evil.example:{port}"),
        format!("localhost:{}", port.wrapping_add(1)),
        "localhost".to_owned(),
    ] {
        let foreign =
            format!("Host: {host}\r\nOrigin: http://{host}\r\nContent-Type: application/json\r\n");
        let with_token = format!("{foreign}X-Exoglove-Token: {}\r\n", token().as_hex());
        for path in GETS {
            let (code, body) = raw(addr, "GET", path, &foreign, "");
            assert_eq!(code, 403, "GET {path} with Host {host}: {body}");
            assert!(body.contains("Host") && !body.contains('\n'), "{body}");
        }
        // Even with the token (a leaked token is not enough from another site).
        for (path, req) in POSTS {
            let (code, body) = raw(addr, "POST", path, &with_token, req);
            assert_eq!(code, 403, "POST {path} with Host {host}: {body}");
        }
        let head = ws_head(addr, &foreign);
        assert!(
            head.starts_with("HTTP/1.1 403"),
            "/ws with Host {host}: {head}"
        );
        // No Origin at all (a script, not a browser): still refused.
        let head = ws_head(addr, &format!("Host: {host}\r\n"));
        assert!(head.starts_with("HTTP/1.1 403"), "{head}");
    }
    // No Host header at all.
    let (code, _) = raw(addr, "GET", "/", "", "");
    assert!(code == 403 || code == 400, "{code}");
    assert!(control.calls.lock().unwrap().is_empty());
}

/// One request written as is (its request line and headers, `\r\n` each),
/// with `Connection: close`: (status code, body).
fn exchange(addr: SocketAddr, head: &str, body: &str) -> (u16, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let req = format!(
        "{head}Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    s.write_all(req.as_bytes()).unwrap();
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

#[test]
fn a_second_host_header_is_refused_whatever_it_names() {
    let (server, control) = start();
    let addr = server.local_addr();
    let port = addr.port();
    let json = format!(
        "Content-Type: application/json\r\nX-Exoglove-Token: {}\r\n",
        token().as_hex()
    );
    for (first, second) in [
        (addr.to_string(), format!("evil.example:{port}")),
        (format!("evil.example:{port}"), addr.to_string()),
        (addr.to_string(), addr.to_string()),
        (addr.to_string(), format!("localhost:{port}")),
    ] {
        let hosts = format!("Host: {first}\r\nHost: {second}\r\n");
        for path in GETS {
            let (code, body) = exchange(addr, &format!("GET {path} HTTP/1.1\r\n{hosts}"), "");
            assert_eq!(
                code, 403,
                "GET {path} with Host {first} and {second}: {body}"
            );
            assert!(body.contains("Host") && !body.contains('\n'), "{body}");
        }
        for (path, req) in POSTS {
            let (code, body) =
                exchange(addr, &format!("POST {path} HTTP/1.1\r\n{hosts}{json}"), req);
            assert_eq!(
                code, 403,
                "POST {path} with Host {first} and {second}: {body}"
            );
        }
        let head = ws_head(addr, &hosts);
        assert!(
            head.starts_with("HTTP/1.1 403"),
            "/ws with two Hosts: {head}"
        );
    }
    assert!(control.calls.lock().unwrap().is_empty());
    // One good Host still passes.
    let (code, body) = exchange(addr, &format!("GET / HTTP/1.1\r\nHost: {addr}\r\n"), "");
    assert_eq!(code, 200, "{body}");
}

#[test]
fn a_request_line_naming_another_host_is_refused() {
    let (server, control) = start();
    let addr = server.local_addr();
    let port = addr.port();
    let host = format!("Host: {addr}\r\n");
    let json = format!(
        "{host}Content-Type: application/json\r\nX-Exoglove-Token: {}\r\n",
        token().as_hex()
    );
    for authority in [
        "evil.example".to_owned(),
        format!("evil.example:{port}"),
        format!("localhost:{}", port.wrapping_add(1)),
        format!("127.0.0.1:{port}@evil.example"),
        "localhost".to_owned(),
    ] {
        for path in GETS {
            let line = format!("GET http://{authority}{path} HTTP/1.1\r\n");
            let (code, body) = exchange(addr, &format!("{line}{host}"), "");
            assert_eq!(code, 403, "{line}: {body}");
            assert!(body.contains("host") && !body.contains('\n'), "{body}");
        }
        for (path, req) in POSTS {
            let line = format!("POST http://{authority}{path} HTTP/1.1\r\n");
            let (code, body) = exchange(addr, &format!("{line}{json}"), req);
            assert_eq!(code, 403, "{line}: {body}");
        }
    }
    assert!(control.calls.lock().unwrap().is_empty());
    // The absolute form naming this server is this server.
    for authority in [addr.to_string(), format!("localhost:{port}")] {
        let (code, body) = exchange(
            addr,
            &format!("GET http://{authority}/api/info HTTP/1.1\r\n{host}"),
            "",
        );
        assert_eq!(code, 200, "{authority}: {body}");
        let (code, body) = exchange(
            addr,
            &format!("POST http://{authority}/api/force/pause HTTP/1.1\r\n{json}"),
            r#"{"for_s":0}"#,
        );
        assert_eq!(code, 200, "{authority}: {body}");
    }
    assert_eq!(*control.calls.lock().unwrap(), ["pause", "pause"]);
}

#[test]
fn the_loopback_names_are_allowed_and_a_foreign_origin_is_not() {
    let (server, control) = start();
    let addr = server.local_addr();
    let port = addr.port();
    for host in [
        format!("127.0.0.1:{port}"),
        format!("localhost:{port}"),
        format!("LocalHost:{port}"),
        format!("[::1]:{port}"),
    ] {
        let (code, body) = raw(addr, "GET", "/", &format!("Host: {host}\r\n"), "");
        assert_eq!(code, 200, "{host}: {body}");
        let head = ws_head(addr, &format!("Host: {host}\r\nOrigin: http://{host}\r\n"));
        assert!(head.starts_with("HTTP/1.1 101"), "{host}: {head}");
    }
    // The right Host with another site's Origin (a cross-site form or fetch).
    for origin in [
        "http://evil.example",
        "null",
        &format!("https://evil.example:{port}"),
    ] {
        let h = format!("{}Origin: {origin}\r\n", good(addr, &token()));
        for (path, req) in POSTS {
            let (code, body) = raw(addr, "POST", path, &h, req);
            assert_eq!(code, 403, "{path} from {origin}: {body}");
            assert!(body.contains("Origin"), "{body}");
        }
    }
    // The page's own origin, and another allowed name of this server.
    for origin in [format!("http://{addr}"), format!("http://localhost:{port}")] {
        let h = format!("{}Origin: {origin}\r\n", good(addr, &token()));
        let (code, body) = raw(addr, "POST", "/api/force/pause", &h, r#"{"for_s":0}"#);
        assert_eq!(code, 200, "{origin}: {body}");
    }
    // The WebSocket wants the page's own origin (as before).
    let head = ws_head(
        addr,
        &format!("Host: {addr}\r\nOrigin: http://localhost:{port}\r\n"),
    );
    assert!(head.starts_with("HTTP/1.1 403"), "{head}");
    assert_eq!(control.calls.lock().unwrap().len(), 2);
}

#[test]
fn a_state_changing_request_needs_the_token() {
    let (server, control) = start();
    let addr = server.local_addr();
    let no_token = format!("Host: {addr}\r\nContent-Type: application/json\r\n");
    let other = Token::from_bytes([0xc2; 16]);
    let wrong = [
        format!("{no_token}X-Exoglove-Token: {}\r\n", other.as_hex()),
        format!("{no_token}X-Exoglove-Token: \r\n"),
        format!(
            "{no_token}X-Exoglove-Token: {}\r\n",
            &token().as_hex()[..31]
        ),
        format!("{no_token}X-Exoglove-Token: {}0\r\n", token().as_hex()),
        format!(
            "{no_token}X-Exoglove-Token: {}\r\n",
            token().as_hex().to_uppercase()
        ),
    ];
    for (path, req) in POSTS {
        let (code, body) = raw(addr, "POST", path, &no_token, req);
        assert_eq!(code, 403, "{path} without the token: {body}");
        assert!(body.contains("X-Exoglove-Token"), "{body}");
        for h in &wrong {
            let (code, body) = raw(addr, "POST", path, h, req);
            assert_eq!(code, 403, "{path} with a wrong token: {body}");
        }
    }
    // Any other state-changing method, routed or not, is refused too.
    for method in ["PUT", "DELETE", "PATCH"] {
        let (code, _) = raw(addr, method, "/api/stop", &no_token, "{}");
        assert_eq!(code, 403, "{method}");
    }
    assert!(
        control.calls.lock().unwrap().is_empty(),
        "nothing reached the pipeline"
    );
    for (path, req) in POSTS {
        let (code, body) = raw(addr, "POST", path, &good(addr, &token()), req);
        assert_eq!(code, 200, "{path} with the token: {body}");
    }
    assert_eq!(
        *control.calls.lock().unwrap(),
        ["calibrate", "save ada", "place", "release", "pause"]
    );
    // A routed POST of the future (Stop, Rearm) is covered without knowing it.
    let (code, _) = raw(addr, "POST", "/api/stop", &no_token, "{}");
    assert_eq!(code, 403);
    // Reading needs no token.
    let (code, _) = raw(addr, "GET", "/api/info", &format!("Host: {addr}\r\n"), "");
    assert_eq!(code, 200);
}

#[test]
fn the_page_carries_the_token_and_is_not_cached() {
    let (server, _) = start();
    let addr = server.local_addr();
    let mut s = TcpStream::connect(addr).unwrap();
    s.write_all(format!("GET / HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n").as_bytes())
        .unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    let meta = format!(
        r#"<meta name="exoglove-token" content="{}">"#,
        token().as_hex()
    );
    assert!(out.contains(&meta), "{out}");
    assert!(out.to_ascii_lowercase().contains("cache-control: no-store"));
    // The scripts do not (the page hands it to them).
    let (_, js) = raw(addr, "GET", "/app.js", &format!("Host: {addr}\r\n"), "");
    assert!(!js.contains(token().as_hex()));
}

#[cfg(unix)]
#[test]
fn the_run_file_is_private_while_the_server_runs_and_gone_after() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("exoglove");
    let config = ServeConfig::new("127.0.0.1:0".parse().unwrap(), token(), "serial:/dev/pts/3")
        .run_dir(Some(dir.clone()));
    let server = serve(config, Hub::new(), Arc::new(Recorder::default())).unwrap();
    let port = server.local_addr().port();
    let path = dir.join(format!("run-{port}.json"));
    assert_eq!(server.run_file(), Some(path.as_path()));
    let mode = |p: &std::path::Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&path), 0o600);
    assert_eq!(mode(&dir), 0o700);
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(
        info,
        serde_json::json!({
            "schema_version": 1,
            "url": format!("http://127.0.0.1:{port}"),
            "token": token().as_hex(),
            "device": "serial:/dev/pts/3",
            "pid": std::process::id(),
        })
    );
    // Only the file: no temporary left beside it.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    assert!(server.banner().contains(token().as_hex()));
    assert!(server.banner().contains(&path.display().to_string()));
    server.shutdown();
    assert!(!path.exists(), "the run file outlived its server");
}

#[cfg(unix)]
#[test]
fn a_run_directory_open_to_others_is_made_private() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("shared");
    std::fs::create_dir(&dir).unwrap();
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o777)).unwrap();
    let config =
        ServeConfig::new("127.0.0.1:0".parse().unwrap(), token(), "sim").run_dir(Some(dir.clone()));
    let server = serve(config, Hub::new(), Arc::new(Recorder::default())).unwrap();
    assert_eq!(
        std::fs::metadata(&dir).unwrap().permissions().mode() & 0o777,
        0o700
    );
    drop(server);
}
