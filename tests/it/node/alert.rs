//! The early warning over DDS (issue 22): `~/alert` (gearbox_monitor_msgs/Alert, transient-local)
//! raises on a fall of the measurements that the threshold alarm, which watches the upper bound,
//! never sees, says when it began and by how much, and a late joiner gets the alert in force; the
//! predictions carry the band of the measurement beside the band of the amplitude; `~/diagnosis`
//! weighs what the change is.
//! `#[ignore]`d: it starts DDS (tests/interop/node.sh).

use super::*;

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn a_fall_below_the_band_is_alerted_down_where_the_alarm_never_rises() {
    let domain = 97;
    let mut s = fast_settings();
    s.detection.learn_samples = 0;
    s.uncertain.mesh_stiffness.deviation = 0.01;
    s.uncertain.bearing_damping.deviation = 0.01;
    let journal =
        std::env::temp_dir().join(format!("gm_alert_journal_{}.jsonl", std::process::id()));
    let _ = std::fs::remove_file(&journal);
    s.journal_file = journal.display().to_string();
    let _node = NodeUnderTest::start(domain, s, builder(0));
    let peer = Peer::new(domain);
    let w = 600.0;
    let p = peer.wait_for_prediction(w, T);
    assert!(
        p.measurement_lower < p.lower && p.measurement_upper > p.upper,
        "the measurement's band holds the amplitude's and the noise: {p:?}"
    );
    assert_eq!(p.measurement_coverage, 0.95);
    // 20 % below the band's lower bound, for 2 s at 50 Hz.
    let low = 0.8 * p.lower;
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(2) {
        peer.speed.publish(Float64 { data: w }).unwrap();
        peer.measured.publish(Float64 { data: low }).unwrap();
        std::thread::sleep(Duration::from_millis(20));
    }
    let alarms = drain(&peer.alarm);
    assert!(
        alarms.iter().all(|a| !a.asserted),
        "the threshold alarm rose on a fall"
    );
    let got: Vec<Alert> = late_joiner_of(
        domain,
        "/gearbox_monitor/alert",
        "Alert",
        Duration::from_millis(800),
    );
    let a = got.last().expect("no alert state for a late joiner");
    assert_eq!(
        (a.state, a.decision),
        (Alert::STATE_DOWN, Alert::DECISION_EVALUATED),
        "{a:?}"
    );
    let want = (low / p.mean).ln();
    assert!(
        ((1.0 + a.change).ln() - want).abs() < 0.05,
        "change {} for a fall to {:.3} of the mean",
        a.change,
        low / p.mean
    );
    assert!(a.statistic_down > a.threshold && a.residual < -3.0, "{a:?}");
    assert!(a.onset.as_nanos() > 0 && a.onset.as_nanos() <= a.raised_at.as_nanos());
    assert!(
        a.raised_at.as_nanos() - a.onset.as_nanos() < 1_000_000_000,
        "{a:?}"
    );
    assert_eq!(a.channel, "measured");

    // The diagnosis of that change, for a late joiner: every cause weighed, probabilities that
    // sum to one, the onset the alert gave, and a summary.
    let t0 = Instant::now();
    let d = loop {
        let got: Vec<Diagnosis> = late_joiner_of(
            domain,
            "/gearbox_monitor/diagnosis",
            "Diagnosis",
            Duration::from_millis(800),
        );
        if let Some(d) = got.last() {
            break d.clone();
        }
        assert!(t0.elapsed() < T, "no diagnosis on ~/diagnosis");
    };
    assert_eq!(d.channel, "measured");
    assert_eq!(d.hypotheses.len(), 7, "{d:?}");
    let total: f64 = d.hypotheses.iter().map(|h| h.probability).sum();
    assert!((total - 1.0).abs() < 1e-9, "{d:?}");
    assert!(d.samples > 0 && !d.summary.is_empty(), "{d:?}");
    assert!(
        (d.onset.as_nanos() - a.onset.as_nanos()).abs() < 50_000_000,
        "diagnosis onset {:?}, alert onset {:?}",
        d.onset,
        a.onset
    );
    // the test sent one value over and over: noise-free, that is a sensor stuck at a constant
    assert_eq!(d.hypotheses[0].name, "sensor_flat", "{d:?}");
    assert!(d.summary.starts_with("sensor flat line"), "{}", d.summary);

    // The journal holds the alert and the diagnosis beside the alarm's own entries.
    let text = std::fs::read_to_string(&journal).unwrap();
    let entries: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let alert = entries.iter().find(|e| e["kind"] == "alert").expect(&text);
    assert_eq!(
        (alert["from"].as_str(), alert["to"].as_str()),
        (Some("none"), Some("down"))
    );
    assert!(
        alert["text"].as_str().unwrap().contains("early warning"),
        "{alert}"
    );
    let diag = entries
        .iter()
        .find(|e| e["kind"] == "diagnosis")
        .expect(&text);
    assert!(
        diag["text"].as_str().unwrap().contains("sensor flat line"),
        "{diag}"
    );
    let _ = std::fs::remove_file(&journal);
}
