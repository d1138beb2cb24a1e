//! Who may drive the dashboard: the `Host` allow-list, the `Origin` check
//! and the per-run secret [`Token`].
//!
//! - **Host.** Every request (the page, its assets, `/ws`, every `/api/*`)
//!   must name this server in `Host`: the bound address, `localhost`,
//!   `127.0.0.1` or `[::1]`, with the bound port ([`HostPolicy`]). A page of
//!   another site whose DNS name is rebound to 127.0.0.1 sends its own name
//!   (`Host: evil.example:8080`) and is refused with 403. A request with
//!   two `Host` headers is refused (whichever of them is good), and so is
//!   one whose request line names a host of its own (absolute form, `GET
//!   http://evil.example/ HTTP/1.1`) that is not allowed. When the server is
//!   bound to every interface (`0.0.0.0`, `::`), any IP literal with the
//!   port is accepted too: a browser sends an IP literal only for a page
//!   whose origin is that IP, which no DNS record can rebind.
//! - **Origin.** When present it must be `http://` followed by an allowed
//!   host ([`HostPolicy::allows_origin`]); the WebSocket further requires it
//!   to be the page's own (`Origin` = `Host`).
//! - **Token.** Every state-changing request (any method but `GET`, `HEAD`,
//!   `OPTIONS`, `TRACE`: every `POST`, whichever route it names) must carry
//!   the run's token in [`TOKEN_HEADER`]. The dashboard's page gets it from
//!   the HTML the server serves (`<meta name="exoglove-token">`), which a page
//!   of another origin cannot read; local programs read it from the run file
//!   ([`crate::runfile`]).

use std::fmt;
use std::net::{IpAddr, SocketAddr};

/// The request header that carries the token.
pub const TOKEN_HEADER: &str = "x-exoglove-token";

/// Bytes of entropy in a [`Token`] (128 bits).
pub const TOKEN_BYTES: usize = 16;

/// The OS random number generator failed.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw the dashboard's token from the system's random number generator: {source}")]
pub struct TokenError {
    /// What the OS said.
    #[source]
    pub source: getrandom::Error,
}

/// A per-run secret: 128 bits from the OS random number generator, shown
/// and compared as 32 lowercase hex digits. `Debug` does not print it.
#[derive(Clone, PartialEq, Eq)]
pub struct Token {
    hex: String,
}

impl fmt::Debug for Token {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Token(..)")
    }
}

impl Token {
    /// A fresh token from the OS random number generator.
    pub fn generate() -> Result<Token, TokenError> {
        let mut bytes = [0u8; TOKEN_BYTES];
        getrandom::fill(&mut bytes).map_err(|source| TokenError { source })?;
        Ok(Token::from_bytes(bytes))
    }

    /// The token of these bytes (tests, and callers with their own secret).
    pub fn from_bytes(bytes: [u8; TOKEN_BYTES]) -> Token {
        use fmt::Write;
        let mut hex = String::with_capacity(2 * TOKEN_BYTES);
        for b in bytes {
            let _ = write!(hex, "{b:02x}");
        }
        Token { hex }
    }

    /// The token as 32 lowercase hex digits, as clients send it.
    pub fn as_hex(&self) -> &str {
        &self.hex
    }

    /// True when `given` is this token, compared in time that does not
    /// depend on where the two differ (the length, 32, is public).
    ///
    /// Hand-written rather than a dependency: it is a dozen lines, and the
    /// only requirement is that no early exit depends on the secret.
    pub fn matches(&self, given: &[u8]) -> bool {
        let expected = self.hex.as_bytes();
        if given.len() != expected.len() {
            return false;
        }
        let diff = expected
            .iter()
            .zip(given)
            .fold(0u8, |acc, (a, b)| acc | (a ^ b));
        std::hint::black_box(diff) == 0
    }
}

/// The `Host` values (and so the `Origin`s) this server answers to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HostPolicy {
    port: u16,
    /// Allowed hosts without the port, lowercase, IPv6 in brackets.
    names: Vec<String>,
    /// Bound to every interface: any IP literal is allowed too.
    any_ip: bool,
}

impl HostPolicy {
    /// The policy of a server bound to `addr` (the real port, not 0).
    pub fn for_bound(addr: SocketAddr) -> HostPolicy {
        let mut names: Vec<String> = ["localhost", "127.0.0.1", "[::1]"]
            .iter()
            .map(|s| (*s).to_owned())
            .collect();
        let bound = match addr.ip() {
            IpAddr::V4(ip) => ip.to_string(),
            IpAddr::V6(ip) => format!("[{ip}]"),
        };
        if !names.contains(&bound) {
            names.push(bound);
        }
        HostPolicy {
            port: addr.port(),
            names,
            any_ip: addr.ip().is_unspecified(),
        }
    }

    /// The allowed hosts, with the port, for messages.
    pub fn allowed(&self) -> String {
        let mut list: Vec<String> = self
            .names
            .iter()
            .map(|n| format!("{n}:{}", self.port))
            .collect();
        if self.any_ip {
            list.push(format!("any IP address:{}", self.port));
        }
        list.join(", ")
    }

    /// True when `host` (a `Host` header: `name[:port]`) is this server.
    /// Without a port it means port 80.
    pub fn allows_host(&self, host: &str) -> bool {
        let Some((name, port)) = split_host_port(host) else {
            return false;
        };
        if port != self.port {
            return false;
        }
        let name = name.to_ascii_lowercase();
        if self.names.contains(&name) {
            return true;
        }
        self.any_ip && is_ip_literal(&name)
    }

    /// True when `origin` (an `Origin` header) is a page of this server:
    /// `http://` and an allowed host. `null` and other schemes are refused.
    pub fn allows_origin(&self, origin: &str) -> bool {
        origin
            .get(..7)
            .filter(|s| s.eq_ignore_ascii_case("http://"))
            .and_then(|_| origin.get(7..))
            .is_some_and(|rest| self.allows_host(rest))
    }
}

/// `name:port`, `name`, `[v6]:port` or `[v6]` -> (name, port); `None`
/// when malformed (a path, userinfo, an empty or non-numeric port).
fn split_host_port(host: &str) -> Option<(&str, u16)> {
    if host.is_empty() || host.contains(['/', '@', '?', '#', ' ']) {
        return None;
    }
    let (name, port) = if host.starts_with('[') {
        let end = host.find(']')?;
        let (name, rest) = host.split_at(end + 1);
        match rest {
            "" => (name, None),
            _ => (name, Some(rest.strip_prefix(':')?)),
        }
    } else {
        match host.rsplit_once(':') {
            Some((name, port)) => (name, Some(port)),
            None => (host, None),
        }
    };
    if name.is_empty() || (!name.starts_with('[') && name.contains(':')) {
        return None;
    }
    let port = match port {
        None => 80,
        Some(p) if !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()) => p.parse().ok()?,
        Some(_) => return None,
    };
    Some((name, port))
}

fn is_ip_literal(name: &str) -> bool {
    match name.strip_prefix('[').and_then(|n| n.strip_suffix(']')) {
        Some(v6) => v6.parse::<std::net::Ipv6Addr>().is_ok(),
        None => name.parse::<std::net::Ipv4Addr>().is_ok(),
    }
}

/// The warning to print when the server is reachable from other machines
/// (`None` on a loopback address).
pub fn exposure_warning(addr: SocketAddr) -> Option<String> {
    if addr.ip().is_loopback() {
        return None;
    }
    let port = addr.port();
    Some(format!(
        "WARNING: the dashboard listens on {addr}, which other machines can reach.\n\
         WARNING: anyone on the network can watch the live hand stream and the dashboard;\n\
         WARNING: calibrating, saving profiles and pausing force feedback need the token printed below,\n\
         WARNING: but the token and the stream travel unencrypted (plain HTTP).\n\
         WARNING: to use the dashboard from another machine, keep the default --bind 127.0.0.1 and tunnel over ssh:\n\
         WARNING:     ssh -N -L {port}:127.0.0.1:{port} USER@THIS-HOST   # then open http://127.0.0.1:{port}/ there"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn policy(addr: &str) -> HostPolicy {
        HostPolicy::for_bound(addr.parse().unwrap())
    }

    #[test]
    fn the_loopback_names_with_the_port_are_allowed_and_nothing_else() {
        let p = policy("127.0.0.1:8080");
        for ok in [
            "127.0.0.1:8080",
            "localhost:8080",
            "LOCALHOST:8080",
            "[::1]:8080",
        ] {
            assert!(p.allows_host(ok), "{ok}");
        }
        for bad in [
            "evil.example:8080",
            "127.0.0.1:8081",
            "127.0.0.1",
            "localhost",
            "localhost.:8080",
            "127.0.0.2:8080",
            "192.168.1.5:8080",
            "user@127.0.0.1:8080",
            "127.0.0.1:8080/x",
            "127.0.0.1:",
            "127.0.0.1:+8080",
            "[::1]8080",
            "::1:8080",
            "",
            "[::1",
        ] {
            assert!(!p.allows_host(bad), "{bad}");
        }
    }

    #[test]
    fn port_80_may_be_left_out() {
        let p = policy("127.0.0.1:80");
        assert!(p.allows_host("localhost") && p.allows_host("[::1]"));
        assert!(p.allows_host("localhost:80"));
    }

    #[test]
    fn the_bound_address_is_allowed_and_every_ip_when_bound_to_all() {
        let p = policy("192.168.1.5:9000");
        assert!(p.allows_host("192.168.1.5:9000"));
        assert!(!p.allows_host("10.0.0.1:9000"));
        let all = policy("0.0.0.0:9000");
        assert!(all.allows_host("10.0.0.1:9000") && all.allows_host("[fe80::1]:9000"));
        assert!(!all.allows_host("evil.example:9000"));
        assert!(!all.allows_host("10.0.0.1:9001"));
        let v6 = policy("[::1]:9000");
        assert!(v6.allows_host("[::1]:9000") && v6.allows_host("127.0.0.1:9000"));
    }

    #[test]
    fn an_origin_is_http_and_an_allowed_host() {
        let p = policy("127.0.0.1:8080");
        assert!(p.allows_origin("http://127.0.0.1:8080"));
        assert!(p.allows_origin("HTTP://localhost:8080"));
        for bad in [
            "null",
            "https://127.0.0.1:8080",
            "http://evil.example:8080",
            "http://127.0.0.1:8080/",
            "file://",
            "",
        ] {
            assert!(!p.allows_origin(bad), "{bad}");
        }
    }

    #[test]
    fn tokens_are_fresh_hex_and_compare_whole() {
        let a = Token::generate().unwrap();
        let b = Token::generate().unwrap();
        assert_ne!(a, b);
        assert_eq!(a.as_hex().len(), 32);
        assert!(a.as_hex().bytes().all(|c| c.is_ascii_hexdigit()));
        assert!(a.matches(a.as_hex().as_bytes()));
        assert!(!a.matches(b.as_hex().as_bytes()));
        assert!(!a.matches(&a.as_hex().as_bytes()[..31]));
        assert!(!a.matches(b""));
        assert!(
            !a.matches(a.as_hex().to_uppercase().as_bytes())
                || a.as_hex().bytes().all(|c| c.is_ascii_digit())
        );
        assert_eq!(format!("{a:?}"), "Token(..)");
        assert_eq!(
            Token::from_bytes([0xab; TOKEN_BYTES]).as_hex(),
            "abababababababababababababababab"
        );
    }

    #[test]
    fn only_a_non_loopback_bind_warns() {
        assert!(exposure_warning("127.0.0.1:8080".parse().unwrap()).is_none());
        assert!(exposure_warning("[::1]:8080".parse().unwrap()).is_none());
        let w = exposure_warning("0.0.0.0:8080".parse().unwrap()).unwrap();
        assert!(
            w.contains("ssh -N -L 8080:127.0.0.1:8080") && w.contains("token"),
            "{w}"
        );
    }
}
