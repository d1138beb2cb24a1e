//! Haptics commands of a two-glove run: one router for the process, in
//! front of each hand's [`HapticsHub`].
//!
//! The routing is pure and lives in [`exoglove_haptics::hands`]: which hand
//! a message is for (its names start with the hand, `left.index.pip`), the
//! names as the hand's hub takes them (`index.pip`), the refusal of a name
//! without a hand, and a claim of both hands all or nothing. This edge holds
//! the two hubs (each locked on its own, shared with that hand's force
//! loop), decodes OSC (the hand in the address:
//! `/exoglove/left/haptics/force/index/pip`, or `/exoglove/haptics/json`
//! with the names prefixed in the JSON) and serves the listeners
//! ([`crate::haptics::HapticsListener`]) and the dashboard's WebSocket.

use crate::haptics::{CommandHandler, HapticsHub};
use crate::haptics_osc::{self, OscCommand};
use exoglove_core::Hand;
use exoglove_haptics::hands::{self, HandStates, PerHand, Route};
use exoglove_haptics::{Ack, Message, Refusal};

/// The router of a two-glove run: each hand's hub.
#[derive(Clone, Default)]
pub struct HandsRouter {
    hubs: PerHand<HapticsHub>,
}

impl HandsRouter {
    /// A router over each hand's hub.
    pub fn with_hubs(hubs: PerHand<HapticsHub>) -> HandsRouter {
        HandsRouter { hubs }
    }

    /// The hubs, by hand.
    pub fn hubs(&self) -> &PerHand<HapticsHub> {
        &self.hubs
    }

    /// The hub of `hand`.
    pub fn hub_of(&self, hand: Hand) -> &HapticsHub {
        &self.hubs[hand]
    }

    /// One JSON message from client `key`: routed, and its answer.
    pub fn handle(&self, key: &str, bytes: &[u8]) -> Ack {
        self.dispatch(key, hands::route(bytes))
    }

    /// One OSC packet from client `key`: every message routed, and its answer.
    pub fn handle_osc(&self, key: &str, bytes: &[u8]) -> Vec<Ack> {
        haptics_osc::each_message(
            bytes,
            |m| {
                // `/exoglove/HAND/haptics/...`: the hand in the address.
                let (hand, routed) = match hands::osc_hand(&m.addr) {
                    Ok(None) => (None, None),
                    Ok(Some((hand, addr))) => {
                        let mut routed = m.clone();
                        routed.addr = addr;
                        (Some(hand), Some(routed))
                    }
                    Err(r) => return Ack::refused(r, None),
                };
                let route = match haptics_osc::command(routed.as_ref().unwrap_or(m)) {
                    Ok(OscCommand::Object(obj)) => hands::route_object(obj, hand),
                    Ok(OscCommand::Json(s)) => hands::parse_object(s.as_bytes())
                        .and_then(|obj| hands::route_object(obj, hand)),
                    Err(r) => Err(r),
                };
                self.dispatch(key, route)
            },
            |r| Ack::refused(r, None),
        )
    }

    /// Client `key` is gone: its claim ends on both hands.
    pub fn disconnect(&self, key: &str) {
        for (_, hub) in self.hubs.iter() {
            hub.disconnect(key);
        }
    }

    /// Applies a route to the hubs, each locked only while it applies its part.
    fn dispatch(&self, key: &str, route: Result<Route, Refusal>) -> Ack {
        hands::dispatch(&mut Hubs(&self.hubs), key, route)
    }
}

/// The hubs as the pure router's [`HandStates`].
struct Hubs<'a>(&'a PerHand<HapticsHub>);

impl HandStates for Hubs<'_> {
    fn apply(&mut self, hand: Hand, key: &str, m: Result<Message, Refusal>) -> Ack {
        self.0[hand].apply(key, m)
    }

    fn holds(&self, hand: Hand, key: &str) -> bool {
        let mine = format!("({key})");
        self.0[hand].holder().is_some_and(|h| h.ends_with(&mine))
    }
}

impl CommandHandler for HandsRouter {
    fn handle(&self, key: &str, bytes: &[u8]) -> Ack {
        HandsRouter::handle(self, key, bytes)
    }

    fn handle_osc(&self, key: &str, bytes: &[u8]) -> Vec<Ack> {
        HandsRouter::handle_osc(self, key, bytes)
    }

    fn disconnect(&self, key: &str) {
        HandsRouter::disconnect(self, key);
    }

    /// The run has one token: either hub's test is the run's.
    fn may_carry_token(&self, bytes: &[u8]) -> bool {
        self.hubs.iter().any(|(_, hub)| hub.may_carry_token(bytes))
    }

    /// A datagram names no hand before it is decoded: both hands count it.
    fn note_dropped(&self, n: u64) {
        for (_, hub) in self.hubs.iter() {
            hub.note_dropped(n);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use exoglove_core::JointName;
    use exoglove_haptics::{Code, Haptics, JointInfo};
    use proptest::prelude::*;

    const T: &str = "T";

    fn router() -> HandsRouter {
        let hubs = PerHand::from_fn(|_| {
            let hub = HapticsHub::default();
            let joints = ["index.mp", "index.pip"]
                .into_iter()
                .map(|j| JointInfo {
                    name: JointName::parse(j).unwrap(),
                    max_force_n: 12.0,
                    max_torque_nmm: 200.0,
                })
                .collect();
            hub.install(Haptics::new(joints, Some(T.into())));
            hub.set_time(1_000);
            hub
        });
        HandsRouter::with_hubs(hubs)
    }

    /// The force set-points of `hand`'s joints (None: no client force).
    fn forces(r: &HandsRouter, hand: Hand) -> Vec<Option<f64>> {
        r.hub_of(hand)
            .with(|h| {
                h.overrides()
                    .iter()
                    .map(|o| match o.force {
                        Some(exoglove_force::ClientForce::Newtons(n)) => Some(n),
                        Some(exoglove_force::ClientForce::TorqueNmm(t)) => Some(-t),
                        None => None,
                    })
                    .collect()
            })
            .unwrap()
    }

    fn send(r: &HandsRouter, key: &str, msg: &str) -> Ack {
        r.handle(key, msg.as_bytes())
    }

    const CLAIM: &str = r#"{"op":"claim","client":"app","token":"T"}"#;

    #[test]
    fn a_command_to_a_left_joint_changes_only_the_left_hand() {
        let r = router();
        assert!(send(&r, "udp a", CLAIM).ok);
        let a = send(
            &r,
            "udp a",
            r#"{"op":"force","joint":"left.index.pip","force_n":3,"token":"T","id":4}"#,
        );
        assert!(a.ok, "{}", a.to_json());
        assert_eq!(a.ack, Some(4));
        assert_eq!(forces(&r, Hand::Left), [None, Some(3.0)]);
        assert_eq!(forces(&r, Hand::Right), [None, None]);
        let a = send(
            &r,
            "udp a",
            r#"{"op":"force","joint":"right.index.mp","force_n":2,"token":"T"}"#,
        );
        assert!(a.ok, "{}", a.to_json());
        assert_eq!(forces(&r, Hand::Right), [Some(2.0), None]);
        assert_eq!(forces(&r, Hand::Left), [None, Some(3.0)]);
        // The leases run out in each hand's own device time.
        r.hub_of(Hand::Left).set_time(1_000 + 100_000);
        assert_eq!(forces(&r, Hand::Left), [None, None]);
        assert_eq!(forces(&r, Hand::Right), [Some(2.0), None]);
        // A release of both ends the rest at once.
        assert!(send(&r, "udp a", r#"{"op":"release","token":"T"}"#).ok);
        assert_eq!(forces(&r, Hand::Right), [None, None]);
    }

    #[test]
    fn an_unprefixed_name_is_refused_naming_it_and_the_hands() {
        let r = router();
        assert!(send(&r, "udp a", CLAIM).ok);
        let a = send(
            &r,
            "udp a",
            r#"{"op":"force","joint":"index.pip","force_n":3,"token":"T","id":9}"#,
        );
        assert!(!a.ok);
        assert_eq!(a.ack, Some(9));
        assert_eq!(a.code, Some(Code::UnknownJoint));
        let why = a.reason.unwrap();
        assert!(
            why.contains("index.pip")
                && why.contains("left.index.pip")
                && why.contains("right.index.pip"),
            "{why}"
        );
        for m in [
            r#"{"op":"curl_limit","finger":"index","max_theta_deg":30,"token":"T"}"#,
            r#"{"op":"brake","joint":"middle.index.pip","lock":true,"token":"T"}"#,
            r#"{"op":"scene_remove","name":"wall","token":"T"}"#,
            r#"{"op":"force","joint":"left.index.pip","force_n":3,"token":"T","hand":"left"}"#,
        ] {
            let a = send(&r, "udp a", m);
            assert!(!a.ok, "{m}: {}", a.to_json());
        }
        assert_eq!(forces(&r, Hand::Left), [None, None]);
        assert_eq!(forces(&r, Hand::Right), [None, None]);
    }

    #[test]
    fn a_claim_of_both_is_all_or_nothing_and_may_name_one_hand() {
        let r = router();
        // Another client holds the right hand only.
        let a = send(
            &r,
            "udp b",
            r#"{"op":"claim","client":"other","token":"T","hand":"right"}"#,
        );
        assert!(a.ok, "{}", a.to_json());
        let a = send(&r, "udp a", CLAIM);
        assert!(!a.ok);
        assert_eq!(a.code, Some(Code::Held));
        // ... so the left hand was not kept either.
        assert_eq!(r.hub_of(Hand::Left).holder(), None);
        let a = send(
            &r,
            "udp a",
            r#"{"op":"force","joint":"left.index.pip","force_n":3,"token":"T"}"#,
        );
        assert_eq!(a.code, Some(Code::NotHolder), "{}", a.to_json());
        // One hand each.
        let a = send(
            &r,
            "udp a",
            r#"{"op":"claim","client":"app","token":"T","hand":"left"}"#,
        );
        assert!(a.ok, "{}", a.to_json());
        let a = send(
            &r,
            "udp a",
            r#"{"op":"force","joint":"right.index.pip","force_n":3,"token":"T"}"#,
        );
        assert_eq!(a.code, Some(Code::Held), "{}", a.to_json());
        assert_eq!(forces(&r, Hand::Right), [None, None]);
        // Closing a client ends its claims on both hands.
        r.disconnect("udp b");
        assert_eq!(r.hub_of(Hand::Right).holder(), None);
    }

    #[test]
    fn osc_names_the_hand_in_the_address() {
        use rosc::{OscMessage, OscPacket, OscType, encoder};
        let r = router();
        let pkt = |addr: &str, args: Vec<OscType>| {
            encoder::encode(&OscPacket::Message(OscMessage {
                addr: addr.into(),
                args,
            }))
            .unwrap()
        };
        let t = || OscType::String(T.into());
        let a = r.handle_osc(
            "udp a",
            &pkt(
                "/exoglove/haptics/claim",
                vec![t(), OscType::String("app".into())],
            ),
        );
        assert!(a[0].ok, "{}", a[0].to_json());
        let a = r.handle_osc(
            "udp a",
            &pkt(
                "/exoglove/right/haptics/force/index/pip",
                vec![t(), OscType::Float(2.5)],
            ),
        );
        assert!(a[0].ok, "{}", a[0].to_json());
        assert_eq!(forces(&r, Hand::Right), [None, Some(2.5)]);
        assert_eq!(forces(&r, Hand::Left), [None, None]);
        for addr in [
            "/exoglove/haptics/force/index/pip",
            "/exoglove/up/haptics/force/index/pip",
        ] {
            let a = r.handle_osc("udp a", &pkt(addr, vec![t(), OscType::Float(2.5)]));
            assert!(!a[0].ok, "{addr}: {}", a[0].to_json());
        }
        let json = r#"{"op":"force","joint":"left.index.mp","force_n":1,"token":"T"}"#;
        let a = r.handle_osc(
            "udp a",
            &pkt("/exoglove/haptics/json", vec![OscType::String(json.into())]),
        );
        assert!(a[0].ok, "{}", a[0].to_json());
        assert_eq!(forces(&r, Hand::Left), [Some(1.0), None]);
    }

    proptest! {
        /// Hostile input: no bytes, and no message without the token,
        /// change either hand.
        #[test]
        fn hostile_input_changes_nothing(
            bytes in proptest::collection::vec(any::<u8>(), 0..600),
            joint in "(left|right|up)?\\.?(index|middle)\\.(pip|mp)",
            force in -1e3f64..1e3,
        ) {
            let r = router();
            // A client holds both hands, with the token; the others have none.
            prop_assert!(send(&r, "udp a", CLAIM).ok);
            let _ = r.handle("udp x", &bytes);
            let _ = r.handle_osc("udp x", &bytes);
            let m = format!(r#"{{"op":"force","joint":"{joint}","force_n":{force},"token":"U"}}"#);
            prop_assert!(!send(&r, "udp a", &m).ok);
            let m = format!(r#"{{"op":"force","joint":"{joint}","force_n":{force}}}"#);
            prop_assert!(!send(&r, "udp a", &m).ok);
            prop_assert_eq!(forces(&r, Hand::Left), vec![None, None]);
            prop_assert_eq!(forces(&r, Hand::Right), vec![None, None]);
            prop_assert!(r.hub_of(Hand::Left).holder().unwrap().ends_with("(udp a)"));
        }
    }
}
