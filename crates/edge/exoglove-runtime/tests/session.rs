//! A session through the real runtime: simulated gloves on real
//! pseudo-terminals, the startup calibration, the pipeline, the datagram
//! stream on loopback. One glove and two gloves take the same steps; only
//! the names differ.

use exoglove_runtime::plan::two_simulated_gloves;
use exoglove_runtime::{
    DeviceSpec, Event, Hand, Participant, Plan, ProfileSource, Reporter, Session, Unattended,
};
use std::net::UdpSocket;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Every event as (hand, what), and the rows of each calibration table.
#[derive(Default)]
struct Recorder {
    events: Mutex<Vec<(Option<Hand>, String)>>,
    table_rows: Mutex<Vec<usize>>,
}

impl Reporter for Recorder {
    fn event(&self, hand: Option<Hand>, event: Event<'_>) {
        let what = match &event {
            Event::SimStarted { .. } => "sim",
            Event::CalibratingOnSim => "calibrating",
            Event::Calibrated(t) => {
                self.table_rows.lock().unwrap().push(t.rows.len());
                "calibrated"
            }
            Event::Connected { .. } => "connected",
            Event::Status(_) => "status",
            Event::Warning(_) => "warning",
            _ => "other",
        };
        self.events.lock().unwrap().push((hand, what.to_owned()));
    }
    fn participant(&self, _hand: Option<Hand>, simulated: bool) -> Box<dyn Participant + Send> {
        assert!(simulated, "only the simulated user calibrates here");
        Box::new(Unattended)
    }
}

impl Recorder {
    fn saw(&self, hand: Option<Hand>, what: &str) -> bool {
        self.events
            .lock()
            .unwrap()
            .iter()
            .any(|(h, w)| *h == hand && w == what)
    }
}

/// A plan for the simulated gloves `gloves`, streaming UDP JSON to `rx`
/// for a few seconds.
fn plan(rx: &UdpSocket) -> Plan {
    let mut plan = Plan::one_glove(DeviceSpec::Sim, "sim");
    plan.duration = Some(Duration::from_secs(2));
    plan.streams.udp_out = Some(rx.local_addr().unwrap().to_string());
    plan
}

/// Collects the joint names of the samples `rx` receives (datagrams of
/// JSON lines) on a thread while the run goes on, so that the socket's
/// buffer never holds only the glove that finished last; `finish` stops it
/// once the datagrams in flight have arrived and returns the names.
struct Names {
    done: Arc<std::sync::atomic::AtomicBool>,
    thread: std::thread::JoinHandle<Vec<String>>,
}

impl Names {
    fn collect(rx: &UdpSocket) -> Names {
        let rx = rx.try_clone().unwrap();
        rx.set_read_timeout(Some(Duration::from_millis(200)))
            .unwrap();
        let done = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let flag = Arc::clone(&done);
        let thread = std::thread::spawn(move || {
            let mut names = std::collections::BTreeSet::new();
            let mut buf = vec![0u8; 65536];
            loop {
                match rx.recv(&mut buf) {
                    Ok(n) => {
                        for line in String::from_utf8_lossy(&buf[..n]).lines() {
                            let Ok(v) = serde_json::from_str::<serde_json::Value>(line) else {
                                continue;
                            };
                            if v["type"] == "sample"
                                && let Some(j) = v["joints"].as_object()
                            {
                                names.extend(j.keys().cloned());
                            }
                        }
                    }
                    Err(_) if flag.load(std::sync::atomic::Ordering::Relaxed) => break,
                    Err(_) => {}
                }
            }
            names.into_iter().collect()
        });
        Names { done, thread }
    }

    fn finish(self) -> Vec<String> {
        self.done.store(true, std::sync::atomic::Ordering::Relaxed);
        self.thread.join().unwrap()
    }
}

#[test]
fn one_glove_calibrates_on_the_simulator_and_streams() {
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    let rec = Arc::new(Recorder::default());
    let session = Session::build(plan(&rx), rec.clone()).unwrap();
    assert!(session.dashboard_url().is_none());
    let names = Names::collect(&rx);
    let outcomes = session.run();
    assert_eq!(outcomes.len(), 1);
    assert_eq!(outcomes[0].hand, None, "one glove names no hand");
    let report = outcomes.into_iter().next().unwrap().into_result().unwrap();
    assert!(report.published > 0);
    for what in ["sim", "calibrating", "calibrated", "connected"] {
        assert!(rec.saw(None, what), "no {what} event");
    }
    let desc = exoglove_glove::GloveDescription::default_glove();
    assert_eq!(*rec.table_rows.lock().unwrap(), [desc.joints.len()]);
    let names = names.finish();
    assert!(names.iter().any(|n| n == "index.pip"), "{names:?}");
    assert!(
        names
            .iter()
            .all(|n| !n.starts_with("left.") && !n.starts_with("right."))
    );
}

#[test]
fn two_gloves_take_the_same_steps_and_name_their_hands() {
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    let rec = Arc::new(Recorder::default());
    let mut plan = plan(&rx);
    plan.gloves = two_simulated_gloves();
    let names = Names::collect(&rx);
    let outcomes = Session::build(plan, rec.clone()).unwrap().run();
    let hands: Vec<_> = outcomes.iter().map(|o| o.hand).collect();
    assert_eq!(hands, [Some(Hand::Right), Some(Hand::Left)]);
    for o in outcomes {
        assert!(o.into_result().unwrap().published > 0);
    }
    for hand in Hand::ALL {
        for what in ["sim", "calibrating", "calibrated", "connected"] {
            assert!(
                rec.saw(Some(hand), what),
                "no {what} event of the {hand} hand"
            );
        }
    }
    // Every event of a glove names its hand.
    assert!(!rec.saw(None, "connected") && !rec.saw(None, "calibrated"));
    let names = names.finish();
    for hand in Hand::ALL {
        assert!(
            names.iter().any(|n| n == &format!("{hand}.index.pip")),
            "no {hand}.index.pip in {names:?}"
        );
    }
    assert!(
        names
            .iter()
            .all(|n| n.starts_with("left.") || n.starts_with("right."))
    );
}

#[test]
fn a_plan_is_checked_before_anything_starts() {
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut bad_rate = plan(&rx);
    bad_rate.rate_hz = 0;
    let e = Session::build(bad_rate, Arc::new(Recorder::default()))
        .err()
        .unwrap();
    assert!(e.to_string().contains("--rate"), "{e}");
    let mut two_with_file = plan(&rx);
    two_with_file.gloves = two_simulated_gloves();
    two_with_file.profile = ProfileSource::File("p.json".into());
    let rec = Arc::new(Recorder::default());
    let e = Session::build(two_with_file, rec.clone()).err().unwrap();
    assert!(e.to_string().contains("--user"), "{e}");
    assert!(rec.events.lock().unwrap().is_empty(), "nothing started");
    let mut one_of_a_pair = plan(&rx);
    one_of_a_pair.gloves = two_simulated_gloves();
    one_of_a_pair.gloves[1].hand = Some(Hand::Right);
    let e = Session::build(one_of_a_pair, Arc::new(Recorder::default()))
        .err()
        .unwrap();
    assert!(e.to_string().contains("right, right"), "{e}");
}
