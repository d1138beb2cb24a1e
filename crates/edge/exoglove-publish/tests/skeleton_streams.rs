//! The OpenXR skeleton and `hello`/`status` on each stream, received on a
//! real loopback socket or read back from a real file.

mod support;

use exoglove_core::{Angle, HandPhalanges, JointName};
use exoglove_force::HandLayout;
use exoglove_publish::message::{Hand, hello_json, sample_json, status_json};
use exoglove_publish::skeleton::with_skeleton_json;
use exoglove_publish::{
    CsvRecorder, HelloMsg, JointValue, OscPublisher, Publisher, SampleMsg, SkeletonMsg, StatusMsg,
    UdpJsonPublisher, read_recording,
};
use exoglove_skeleton::{RestPose, SkeletonModel};
use rosc::{OscPacket, OscType};
use std::collections::BTreeMap;
use support::listener;

fn sample(seq: u32) -> SampleMsg {
    SampleMsg {
        session: 1,
        seq,
        device_time_us: 1_000 * u64::from(seq),
        capture_ns: 1_765_000_000_000_000_000,
        publish_ns: 1_765_000_000_000_001_000,
        joints: BTreeMap::from([(
            "index.mp".to_owned(),
            JointValue {
                theta_rad: 0.5,
                alpha_rad: 1.25,
                ok: true,
            },
        )]),
        forces_n: vec![0.5],
        force: None,
    }
}

fn skeleton(theta_rad: f64) -> SkeletonMsg {
    let m = SkeletonModel::new(
        &HandLayout::default(),
        &HandPhalanges::new(),
        &RestPose::default(),
    )
    .unwrap();
    let a: BTreeMap<JointName, Angle> = ["index.mp", "index.pip", "index.dip"]
        .into_iter()
        .map(|n| (JointName::parse(n).unwrap(), Angle::from_rad(theta_rad)))
        .collect();
    SkeletonMsg::from_pose(&m.pose(Hand::Right, &a).unwrap())
}

fn hello() -> HelloMsg {
    HelloMsg::new(
        "0.1.0".into(),
        Some("00c0ffee".into()),
        Some("1.2.3".into()),
        vec![],
    )
    .with_handedness(Hand::Left)
}

fn status() -> StatusMsg {
    StatusMsg {
        session: 1,
        haptics: None,
        connected: true,
        rate_hz: 1000.0,
        drops: 3,
        corrupt_frames: 1,
        latency_p50_us: 10.0,
        latency_p99_us: 20.0,
        latency_max_us: 30.0,
        reconnects: 2,
        note: None,
        stop_latched: true,
        watchdog_trips: 4,
    }
}

#[test]
fn osc_carries_the_skeleton_hello_and_status() {
    let (rx, addr) = listener();
    let mut p = OscPublisher::new(&addr).unwrap();
    let s = sample(1);
    let sk = skeleton(0.5);
    p.publish_skeleton(&s, &sk, &with_skeleton_json(&sample_json(&s), &sk))
        .unwrap();
    let mut buf = [0u8; 65_536];
    let n = rx.recv(&mut buf).unwrap();
    let (_, OscPacket::Bundle(b)) = rosc::decoder::decode_udp(&buf[..n]).unwrap() else {
        panic!("not a bundle")
    };
    let tip = b
        .content
        .iter()
        .find_map(|m| match m {
            OscPacket::Message(m) if m.addr == "/exoglove/skeleton/index_tip" => Some(m.clone()),
            _ => None,
        })
        .expect("index tip");
    assert_eq!(tip.args.len(), 9);
    let j = &sk.joints[10];
    #[allow(clippy::cast_possible_truncation)]
    for (k, want) in j.position_m.iter().chain(&j.orientation_xyzw).enumerate() {
        assert_eq!(tip.args[k], OscType::Float(*want as f32), "arg {k}");
    }
    assert_eq!(tip.args[8], OscType::Bool(true));
    let skeleton_msgs = b
        .content
        .iter()
        .filter(|m| matches!(m, OscPacket::Message(m) if m.addr.starts_with("/exoglove/skeleton/")))
        .count();
    assert_eq!(skeleton_msgs, 26);

    // Two gloves in one run: `right.index.mp` puts the hand in the skeleton's addresses.
    let mut two = sample(2);
    two.joints = two
        .joints
        .into_iter()
        .map(|(k, v)| (format!("right.{k}"), v))
        .collect();
    p.publish_skeleton(&two, &sk, "").unwrap();
    let n = rx.recv(&mut buf).unwrap();
    let (_, OscPacket::Bundle(b)) = rosc::decoder::decode_udp(&buf[..n]).unwrap() else {
        panic!("not a bundle")
    };
    let addrs: Vec<&str> = b
        .content
        .iter()
        .filter_map(|m| match m {
            OscPacket::Message(m) => Some(m.addr.as_str()),
            _ => None,
        })
        .collect();
    assert!(
        addrs.contains(&"/exoglove/right/skeleton/index_tip"),
        "{addrs:?}"
    );
    assert!(addrs.contains(&"/exoglove/right/index/mp"), "{addrs:?}");

    p.hello(&hello(), &hello_json(&hello())).unwrap();
    let n = rx.recv(&mut buf).unwrap();
    let (_, OscPacket::Message(m)) = rosc::decoder::decode_udp(&buf[..n]).unwrap() else {
        panic!("not a message")
    };
    assert_eq!(m.addr, "/exoglove/hello");
    assert_eq!(m.args[2], OscType::String("00c0ffee".into()));
    assert_eq!(m.args[4], OscType::String("left".into()));

    p.status(&status(), &status_json(&status())).unwrap();
    let n = rx.recv(&mut buf).unwrap();
    let (_, OscPacket::Message(m)) = rosc::decoder::decode_udp(&buf[..n]).unwrap() else {
        panic!("not a message")
    };
    assert_eq!(m.addr, "/exoglove/status");
    assert_eq!(m.args[0], OscType::Bool(true));
    assert_eq!(m.args[3], OscType::Long(3));
    assert_eq!(m.args[7], OscType::Bool(true));
}

#[test]
fn udp_json_sends_the_skeleton_inside_the_sample() {
    let (rx, addr) = listener();
    let mut p = UdpJsonPublisher::new(&addr).unwrap();
    let s = sample(2);
    let sk = skeleton(0.25);
    p.publish_skeleton(&s, &sk, &with_skeleton_json(&sample_json(&s), &sk))
        .unwrap();
    let mut buf = [0u8; 65_536];
    let n = rx.recv(&mut buf).unwrap();
    let v: serde_json::Value = serde_json::from_slice(&buf[..n]).unwrap();
    assert_eq!(v["type"], "sample");
    assert_eq!(v["skeleton"]["handedness"], "right");
    let back: SkeletonMsg = serde_json::from_value(v["skeleton"].clone()).unwrap();
    assert_eq!(back, sk);
    p.hello(&hello(), &hello_json(&hello())).unwrap();
    let n = rx.recv(&mut buf).unwrap();
    let v: serde_json::Value = serde_json::from_slice(&buf[..n]).unwrap();
    assert_eq!(
        (v["type"].as_str(), v["handedness"].as_str()),
        (Some("hello"), Some("left"))
    );
    assert_eq!(v["device_id"], "00c0ffee");
}

#[test]
fn csv_records_the_skeleton_in_unit_named_columns_and_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.csv");
    let mut rec = CsvRecorder::create(&path).unwrap();
    let samples: Vec<SampleMsg> = (0..3).map(sample).collect();
    for (i, s) in samples.iter().enumerate() {
        let sk = skeleton(0.1 * i as f64);
        rec.publish_skeleton(s, &sk, "").unwrap();
    }
    // A sample without the skeleton does not fit this header.
    let e = rec.publish(&sample(9), "").unwrap_err();
    assert!(e.to_string().contains("skeleton"), "{e}");
    rec.flush().unwrap();
    drop(rec);
    let text = std::fs::read_to_string(&path).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert!(header.contains(&"xr.index_tip.x_m"), "{header:?}");
    assert!(header.contains(&"xr.palm.radius_m"));
    assert_eq!(header.last(), Some(&"xr.little_tip.measured"));
    let row: Vec<&str> = text.lines().nth(2).unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let sk = skeleton(0.1);
    let got: f64 = row[col("xr.index_tip.y_m")].parse().unwrap();
    assert_eq!(got.to_bits(), sk.joints[10].position_m[1].to_bits());
    assert_eq!(row[col("xr.index_tip.measured")], "1");
    let r = read_recording(&path).unwrap();
    assert_eq!(r.samples, samples);
    assert_eq!(r.force_channels, 1);
}
