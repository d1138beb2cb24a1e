//! A claim across a latched Stop and its rearm, through the force loop the
//! run drives (`ForceFeedback` with the haptics hub): the Stop drops every
//! lease and refuses commands (`inhibited`); after the rearm the old
//! holder's renewal is accepted (the claim stays, as docs/haptics.md says),
//! however long the Stop lasted in device time.

use exoglove_core::Angle;
use exoglove_force::ClientForce;
use exoglove_glove::{GloveDescription, HandModel};
use exoglove_haptics::Code;
use exoglove_live::Actuator;
use exoglove_live::force::ForceFeedback;
use exoglove_live::haptics::HapticsHub;
use exoglove_protocol::{ArrayVec, CommandBody, Sample};

const KEY: &str = "udp 127.0.0.1:50123";

fn renew(hub: &HapticsHub, id: u64) -> exoglove_haptics::Ack {
    let m = format!(
        r#"{{"op":"force","joint":"index.pip","force_n":3,"ttl_ms":100,"token":"T","id":{id}}}"#
    );
    hub.handle(KEY, m.as_bytes())
}

fn pip_force(hub: &HapticsHub) -> Option<ClientForce> {
    hub.with(|h| {
        let i = h
            .joints()
            .iter()
            .position(|j| j.name.to_string() == "index.pip")
            .unwrap();
        h.overrides()[i].force
    })
    .flatten()
}

#[test]
fn the_old_holders_renewal_after_a_stop_and_a_rearm_is_accepted() {
    let d = GloveDescription::default_glove();
    let hand = HandModel::nominal(&d).unwrap();
    let scene = exoglove_force::Scene::from_toml_str(exoglove_force::SPHERE_SCENE_TOML).unwrap();
    let hub = HapticsHub::default();
    let mut ff = ForceFeedback::new(&hand, scene, &exoglove_force::ForceSettings::default())
        .unwrap()
        .with_haptics(&hub, &hand, Some("T".into()));
    // An open hand (10 deg everywhere) reading zero force.
    let mut counts = vec![0u32; 8];
    for j in &d.joints {
        let (_, m) = hand.joints().find(|(s, _)| s.name == j.name).unwrap();
        counts[j.sensor.channel] = j
            .sensor
            .counts(m.alpha(Angle::from_deg(10.0)).unwrap())
            .unwrap();
    }
    let mut readings = Vec::new();
    hand.evaluate(&counts, &mut readings).unwrap();
    let mut sample = Sample::default();
    for c in &counts {
        sample.angle_counts.push(u16::try_from(*c).unwrap());
    }
    sample.force_counts = ArrayVec::from_iter([0; 8]);
    let forces = vec![0.0; 8];
    let mut out: Vec<CommandBody> = Vec::new();
    let mut t = 0u64;
    let mut step = |ff: &mut ForceFeedback, n: usize| {
        for _ in 0..n {
            t += 1000;
            sample.device_time_us = t;
            ff.on_sample(t, &hand, &sample, &readings, &forces, &mut out);
        }
    };
    step(&mut ff, 10);
    let a = hub.handle(KEY, br#"{"op":"claim","client":"app","token":"T","id":1}"#);
    assert!(a.ok, "{}", a.to_json());
    let a = renew(&hub, 2);
    assert!(a.ok, "{}", a.to_json());
    step(&mut ff, 1);
    assert_eq!(pip_force(&hub), Some(ClientForce::Newtons(3.0)));

    // A Stop latches: the lease is dropped at once, renewals refused saying why.
    ff.on_latch(true);
    assert_eq!(pip_force(&hub), None);
    let a = renew(&hub, 3);
    assert_eq!(a.code, Some(Code::Inhibited), "{}", a.to_json());
    assert!(a.reason.unwrap().contains("Stop"));
    // Two seconds of device time latched (the glove streams on; the loop
    // commands nothing), renewals refused at 60 Hz the while.
    for k in 0..120u64 {
        step(&mut ff, 16);
        let a = renew(&hub, 100 + k);
        assert_eq!(a.code, Some(Code::Inhibited), "{}", a.to_json());
        assert_eq!(pip_force(&hub), None);
    }
    assert!(hub.holder().is_some(), "the claim stays while latched");

    // The rearm: the next samples come, and the old holder renews.
    ff.on_latch(false);
    step(&mut ff, 1);
    assert_eq!(
        pip_force(&hub),
        None,
        "nothing moves by itself after a rearm"
    );
    let a = renew(&hub, 9);
    assert!(a.ok, "the documented answer is acceptance: {}", a.to_json());
    assert!(
        hub.holder()
            .unwrap()
            .starts_with("app (udp 127.0.0.1:50123)")
    );
    step(&mut ff, 1);
    assert_eq!(pip_force(&hub), Some(ClientForce::Newtons(3.0)));
    let state = ff.state().unwrap();
    assert!(state.holder.unwrap().starts_with("app "));
    // ... and a holder that stops renewing loses it one lease later.
    step(&mut ff, 100);
    assert_eq!(pip_force(&hub), None);
    assert!(hub.holder().is_none());
}
