//! The Unity receiver (compiled against its stand-in UnityEngine types by
//! Mono's C# compiler) on a two-glove stream: a component set to one hand
//! takes that hand's samples, all of them, with its own sequence count,
//! and skips the other hand's.

use std::collections::BTreeMap;
use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
mod mono;

const HARNESS: &str = r#"
using System;
using System.IO;
using Exoglove;

static class Harness
{
    static int Main(string[] args)
    {
        var names = new[] { "left", "right", "" };
        var rx = new ExogloveUdpReceiver[names.Length];
        var wrong = new long[names.Length];
        for (int i = 0; i < names.Length; i++) rx[i] = new ExogloveUdpReceiver { hand = names[i] };
        foreach (var line in File.ReadAllLines(args[0]))
        {
            for (int i = 0; i < names.Length; i++)
            {
                rx[i].HandleLine(line);
                ExogloveSample s;
                if (rx[i].TryGetLatest(out s) && (s.Hand ?? "") != names[i]) wrong[i]++;
            }
        }
        for (int i = 0; i < names.Length; i++)
        {
            double theta;
            bool pip = rx[i].TryGetTheta("index.pip", out theta);
            Console.WriteLine("HAND {0} {1} {2} {3} {4} {5} {6}", names[i] == "" ? "-" : names[i],
                rx[i].SampleCount, rx[i].Drops, rx[i].OtherHand, rx[i].Malformed, wrong[i], pip);
        }
        return 0;
    }
}
"#;

#[test]
#[ignore = "needs Mono's C# compiler (apt-get install -y mono-mcs); run with -- --ignored"]
fn unity_receiver_of_one_hand_takes_all_of_its_samples_from_a_two_glove_stream() {
    let dir = tempfile::tempdir().unwrap();
    let exe = mono::compile_harness(dir.path(), "ExogloveUdpReceiver.cs", HARNESS);
    // A two-glove run's UDP JSON stream, captured.
    let hands = dir.path().join("hands.toml");
    std::fs::write(
        &hands,
        "[[hand]]\nhand = \"left\"\ndevice = \"sim\"\n\n[[hand]]\nhand = \"right\"\ndevice = \"sim\"\n",
    )
    .unwrap();
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    rx.set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let mut run = Command::new(env!("CARGO_BIN_EXE_exoglove"))
        .args(["run", "--no-web", "-q", "--duration", "4", "--hands"])
        .arg(&hands)
        .args(["--udp-out", &rx.local_addr().unwrap().to_string()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut buf = vec![0u8; 65_536];
    let mut lines = Vec::new();
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(120) && run.try_wait().unwrap().is_none() {
        if let Ok(n) = rx.recv(&mut buf) {
            lines.push(String::from_utf8(buf[..n].to_vec()).unwrap());
        }
    }
    let _ = run.kill();
    let _ = run.wait();
    // Per hand: its messages, its samples, and the gaps in its seq.
    let mut messages: BTreeMap<String, u64> = BTreeMap::new();
    let mut samples: BTreeMap<String, Vec<u64>> = BTreeMap::new();
    for l in &lines {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        let hand = v["hand"]
            .as_str()
            .expect("a two-glove message names its hand");
        *messages.entry(hand.to_owned()).or_default() += 1;
        if v["type"] == "sample" {
            samples
                .entry(hand.to_owned())
                .or_default()
                .push(v["seq"].as_u64().unwrap());
        }
    }
    assert_eq!(samples.len(), 2, "both hands stream: {messages:?}");
    let capture = dir.path().join("stream.jsonl");
    std::fs::write(&capture, lines.concat()).unwrap();
    let out = Command::new("mono")
        .arg(&exe)
        .arg(&capture)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let row = |hand: &str| -> Vec<String> {
        text.lines()
            .find(|l| l.starts_with(&format!("HAND {hand} ")))
            .unwrap_or_else(|| panic!("no {hand} in {text}"))
            .split(' ')
            .skip(2)
            .map(str::to_owned)
            .collect()
    };
    let total = lines.len() as u64;
    for hand in ["left", "right"] {
        let r = row(hand);
        let n = |i: usize| r[i].parse::<u64>().unwrap();
        let seqs = &samples[hand];
        let gaps: u64 = seqs.windows(2).map(|w| w[1].saturating_sub(w[0] + 1)).sum();
        // Every sample of its hand taken (none taken for stale by the
        // other glove's numbering), the other hand's skipped, and only
        // its own hand's sample ever the latest.
        assert_eq!(n(0), seqs.len() as u64, "{hand} samples: {text}");
        assert!(n(1) <= gaps, "{hand} drops {} > gaps {gaps}: {text}", n(1));
        assert_eq!(n(2), total - messages[hand], "{hand} other hand: {text}");
        assert_eq!((n(3), n(4)), (0, 0), "{hand} malformed, wrong hand: {text}");
        // The rig is mapped by plain names whichever hand it shows.
        assert_eq!(r[5], "True", "{hand} index.pip: {text}");
    }
    // The default component is for a one-glove stream: it skips both hands.
    let r = row("-");
    assert_eq!(r[0], "0", "{text}");
    assert_eq!(r[2], total.to_string(), "{text}");
}
