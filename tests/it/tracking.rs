//! The node's tracked channels without DDS (`node::tracked`): raw waveforms of two sensors and a
//! keyphasor in; per channel the tracked vector, the band of its own surrogate and its own alarm out.
//! A plant whose mesh-order vibration grows shows it at the mesh channel and not at 1X.

use std::sync::Arc;

use gearbox_monitor::config::tracking::ChannelConfig;
use gearbox_monitor::config::Config;
use gearbox_monitor::msgs::{Header, Time, Waveform};
use gearbox_monitor::node::monitor::ChannelInfo;
use gearbox_monitor::node::tracked::{channel_info, TrackedOutput, Tracking, TrackingRejected};
use gearbox_monitor::node::{BandModel, BandModelBuilder};
use gearbox_monitor::signal::{Amplitude, Component, Record, SpeedProfile, Synth};
use gearbox_monitor::surrogate::RotorBandBuilder;
use gearbox_monitor::units;
use rand::rngs::StdRng;
use rand::SeedableRng;

/// Unix time of the record's start: the trackers must cope with large stamps [s].
pub const T0: f64 = 1_765_000_000.0;

pub struct Setup {
    pub cfg: Config,
    pub models: Vec<Arc<dyn BandModel>>,
    pub infos: Vec<ChannelInfo>,
}

pub fn setup() -> Setup {
    let cfg = Config::default_builtin();
    let mut models: Vec<Arc<dyn BandModel>> = Vec::new();
    let mut infos = Vec::new();
    for (i, ch) in cfg.tracking.channels.iter().enumerate() {
        let b = RotorBandBuilder::for_channel(&cfg, ch).unwrap();
        let params = cfg.node.uncertain_params();
        models.push(BandModelBuilder::build(&b, &params, 10 + i as u64).unwrap());
        let sensor = cfg.tracking.sensor(&ch.sensor).unwrap();
        infos.push(channel_info(
            &ch.name,
            b.order(),
            b.quantity(),
            b.monitored_node(),
            sensor.direction,
            cfg.tracking.tracker.reference,
        ));
    }
    Setup { cfg, models, infos }
}

pub fn channel<'a>(cfg: &'a Config, name: &str) -> (usize, &'a ChannelConfig) {
    cfg.tracking
        .channels
        .iter()
        .enumerate()
        .find(|(_, c)| c.name == name)
        .unwrap()
}

/// A 20 s run-up 5600 → 6100 r/min at `fs` [Hz]: the channel's order at the band's mean × `gain(Ω)`,
/// another order as a nuisance, noise at 20 dB SNR.
pub fn record(
    model: Arc<dyn BandModel>,
    order: f64,
    nuisance: f64,
    gain: impl Fn(f64) -> f64 + Send + Sync + 'static,
    fs: f64,
    seed: u64,
) -> Record {
    let mean = move |w: f64| model.predict(w).mean * gain(w);
    let nuisance_amplitude = mean(units::rpm(5600.0)) * 0.5;
    Synth {
        profile: SpeedProfile::Ramp {
            from: units::rpm(5600.0),
            to: units::rpm(6100.0),
            duration: 20.0,
        },
        start_angle: 0.3,
        components: vec![
            Component {
                order,
                amplitude: Amplitude::OfSpeed(Box::new(mean)),
                phase: 0.7,
            },
            Component {
                order: nuisance,
                amplitude: Amplitude::Constant(nuisance_amplitude),
                phase: -1.1,
            },
        ],
        sample_rate: fs,
        duration: 20.0,
        snr_db: Some(20.0),
        speed_rate: 100.0,
    }
    .generate(&mut StdRng::seed_from_u64(seed))
    .unwrap()
}

pub fn waveform(info: &ChannelInfo, sensor: &str, fs: f64, t: f64, samples: &[f64]) -> Waveform {
    Waveform {
        header: Header {
            stamp: Time::from_secs_f64(T0 + t),
            frame_id: String::new(),
        },
        sensor: sensor.into(),
        node: info.node,
        direction: Waveform::DIRECTION_X,
        quantity: info.quantity.code(),
        sample_rate: fs,
        samples: samples.to_vec(),
    }
}

/// Every output with the record time it was produced at, and each channel's alarm output after
/// every 100 ms step.
type Fed = (Vec<(f64, TrackedOutput)>, Vec<(f64, Vec<bool>)>);

/// Feeds both records in 100 ms messages with the keyphasor pulses of each 100 ms.
fn feed(
    s: &Setup,
    tracking: &mut Tracking,
    streams: &[(usize, &str, &Record)],
    pulses: &[f64],
) -> Fed {
    let mut out = Vec::new();
    let mut asserted = Vec::new();
    for step in 0..200 {
        let (a, b) = (step as f64 * 0.1, (step + 1) as f64 * 0.1);
        let p: Vec<Time> = pulses
            .iter()
            .filter(|&&t| t >= a && t < b)
            .map(|t| Time::from_secs_f64(T0 + t))
            .collect();
        tracking.on_pulses(&p);
        for &(ch, sensor, r) in streams {
            let n0 = (a * r.sample_rate).round() as usize;
            let n1 = ((b * r.sample_rate).round() as usize).min(r.samples.len());
            let w = waveform(&s.infos[ch], sensor, r.sample_rate, a, &r.samples[n0..n1]);
            for o in tracking.on_waveform(b, &w, &s.models).unwrap() {
                out.push((b, o));
            }
        }
        let now = tracking.monitors().iter().map(|m| m.verdict().asserted);
        asserted.push((b, now.collect()));
    }
    (out, asserted)
}

#[test]
fn each_channel_tracks_its_order_against_its_own_band_and_alarm() {
    let s = setup();
    let (i1, _) = channel(&s.cfg, "order1_x");
    let (im, _) = channel(&s.cfg, "mesh_x");
    // The mesh-order vibration grows 60 % above 5850 r/min (10 s into the run-up).
    let fault = units::rpm(5850.0);
    let probe = record(s.models[i1].clone(), 1.0, 2.0, |_| 1.0, 25_600.0, 1);
    let accel = record(
        s.models[im].clone(),
        46.0,
        1.0,
        move |w| if w > fault { 1.6 } else { 1.0 },
        25_600.0,
        2,
    );
    let mut tracking = Tracking::new(&s.cfg.tracking, s.infos.clone(), &s.cfg.node, 0.0).unwrap();
    let (out, asserted) = feed(
        &s,
        &mut tracking,
        &[(i1, "probe_x", &probe), (im, "accel_x", &accel)],
        &probe.pulses,
    );
    let of = |ch: usize| out.iter().filter(move |(_, o)| o.channel == ch);
    // 16-revolution blocks, half overlapping: a new estimate every 8 revolutions (≈ 12/s).
    for ch in [i1, im] {
        let n = of(ch).count();
        assert!((200..=260).contains(&n), "channel {ch}: {n} estimates");
    }
    for (_, o) in &out {
        let info = &s.infos[o.channel];
        assert_eq!(o.prediction.channel, info.name);
        assert_eq!(o.track.channel, info.name);
        assert_eq!(o.prediction.order, info.order);
        assert_eq!(o.prediction.quantity, info.quantity.code());
        assert_eq!(o.prediction.shaft_speed, o.track.shaft_speed);
        assert!(o.track.has_phase, "a keyphasor gives the phase");
        assert!(o.prediction.in_range);
    }
    // Tracked amplitudes against the truth at the block's speed, away from the fault's step
    // (the amplitude varies along the run-up: the block averages over ±8 revolutions).
    for (ch, gain) in [(i1, 1.0), (im, 1.0)] {
        let mut worst: f64 = 0.0;
        for (_, o) in of(ch) {
            let w = o.track.shaft_speed;
            if ch == im && w > fault - units::rpm(30.0) {
                continue;
            }
            let truth = s.models[ch].predict(w).mean * gain;
            worst = worst.max((o.track.amplitude - truth).abs() / truth);
        }
        assert!(
            worst < 0.02,
            "channel {ch}: tracked amplitude {worst:.4} from the truth"
        );
    }
    // 1X stays healthy throughout; the mesh channel raises its alarm after the fault (10 s into
    // the run-up, plus a block and the on-delay) and not before.
    assert!(asserted.iter().all(|(_, a)| !a[i1]), "1X alarm raised");
    let raised = asserted.iter().find(|(_, a)| a[im]).map(|(t, _)| *t);
    let raised = raised.expect("the mesh alarm was raised");
    assert!(
        (10.0..12.0).contains(&raised),
        "the mesh alarm was raised at {raised} s; the fault starts at 10 s"
    );
    assert!(
        tracking.monitors()[im].verdict().asserted,
        "mesh alarm held"
    );
    assert_eq!(tracking.counters().refused_waveforms, 0);
}

/// A tracked channel whose blocks stop says what it lacks: the waveform and its angle reference,
/// not the measured-amplitude channel's inputs (issue 23 item 7).
#[test]
fn a_tracked_channel_gone_quiet_names_its_own_inputs() {
    let s = setup();
    let tracking = Tracking::new(&s.cfg.tracking, s.infos.clone(), &s.cfg.node, 0.0).unwrap();
    let late = s.cfg.node.stale_timeout + 1.0;
    for m in tracking.monitors() {
        let d = m.diagnostics(
            late,
            "/gearbox_monitor",
            &gearbox_monitor::node::worker::RebuildStatus::default(),
            1,
            Header::default(),
        );
        let inputs = d
            .status
            .iter()
            .find(|st| st.name.ends_with("inputs"))
            .expect("an inputs status");
        assert!(
            inputs.message.contains("vibration/waveform")
                && inputs.message.contains("keyphasor")
                && !inputs.message.contains("vibration/measured"),
            "{}: {}",
            m.channel().name,
            inputs.message
        );
    }
}

#[test]
fn bad_waveforms_are_refused_with_the_reason_and_tracking_goes_on() {
    let s = setup();
    let (i1, _) = channel(&s.cfg, "order1_x");
    let probe = record(s.models[i1].clone(), 1.0, 2.0, |_| 1.0, 2560.0, 3);
    let mut tracking = Tracking::new(&s.cfg.tracking, s.infos.clone(), &s.cfg.node, 0.0).unwrap();
    let info = &s.infos[i1];
    let good = |t: f64| {
        let n0 = (t * 2560.0).round() as usize;
        waveform(info, "probe_x", 2560.0, t, &probe.samples[n0..n0 + 256])
    };
    let refused = |tracking: &mut Tracking, w: Waveform| {
        tracking
            .on_waveform(0.0, &w, &s.models)
            .expect_err("refused")
            .to_string()
    };
    let mut w = good(0.0);
    w.sensor = "probe_z".into();
    assert!(refused(&mut tracking, w).contains("probe_z"));
    let mut w = good(0.0);
    w.quantity = Waveform::QUANTITY_ACCELERATION;
    let e = refused(&mut tracking, w);
    assert!(e.contains("quantity") && e.contains("displacement"), "{e}");
    let mut w = good(0.0);
    w.node += 1;
    assert!(refused(&mut tracking, w).contains("node"));
    let mut w = good(0.0);
    w.sample_rate = 0.0;
    assert!(matches!(
        tracking.on_waveform(0.0, &w, &s.models),
        Err(TrackingRejected::Signal(_))
    ));
    let mut w = good(0.0);
    w.samples[10] = f64::NAN;
    assert!(refused(&mut tracking, w).to_lowercase().contains("nan"));
    let mut w = good(0.0);
    w.samples.clear();
    refused(&mut tracking, w);
    assert_eq!(tracking.counters().refused_waveforms, 6);
    assert!(tracking.last_rejection().is_some());
    // Good input after the bad: estimates flow.
    let mut n = 0;
    for k in 0..48 {
        let (a, b) = (k as f64 * 0.1, (k + 1) as f64 * 0.1);
        let p: Vec<Time> = probe
            .pulses
            .iter()
            .filter(|&&t| t >= a && t < b)
            .map(|t| Time::from_secs_f64(T0 + t))
            .collect();
        tracking.on_pulses(&p);
        n += tracking
            .on_waveform(0.0, &good(k as f64 * 0.1), &s.models)
            .unwrap()
            .len();
    }
    assert!(
        n >= 20,
        "{n} estimates after the refusals: {:?}",
        tracking.status("/gm", "gb")
    );
    let status = tracking.status("/gm", "gb");
    assert_eq!(status.level, gearbox_monitor::msgs::DiagnosticStatus::WARN);
    assert!(status
        .values
        .iter()
        .any(|kv| kv.key == "refused_waveforms" && kv.value == "6"));
}
