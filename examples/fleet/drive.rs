//! The DDS side of the driver: one ros2-client Context per driver thread, each feeding a share of
//! the fleet (speed and measured amplitude at the node's rate) and timing its predictions.
//!
//! Sample `seq` of a node carries the speed `BASE + seq · STEP` rad/s, and the node echoes the
//! speed in its prediction, so every prediction names the sample it answers.

use std::cell::RefCell;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use futures::StreamExt;
use gearbox_monitor::host::{self, types};
use gearbox_monitor::msgs::{Float64, Prediction};
use gearbox_monitor::ros_args::{DiscoveryRange, RosEnv};
use ros2_client::{Name, NodeName, NodeOptions, Publisher, Subscription};
use tokio::time::MissedTickBehavior;

/// Speed of sample 0 [rad/s] (3820 r/min, inside the built-in surrogate's 500–15000 r/min).
pub const BASE: f64 = 400.0;
/// Speed step between samples [rad/s]: 720 000 samples stay below 472 rad/s (4510 r/min).
pub const STEP: f64 = 1e-4;

/// One node of the fleet as the driver sees it.
#[derive(Clone, Debug)]
pub struct Target {
    /// Index in the fleet.
    pub index: usize,
    /// Namespace, `/gearbox_NN`.
    pub ns: String,
    /// Samples per second [Hz].
    pub rate: f64,
    /// Room for this many samples (the run stops feeding the node past it).
    pub capacity: usize,
}

/// What the driver threads and the main thread share.
pub struct Shared {
    /// Per node: a prediction has been received.
    pub answered: Vec<AtomicBool>,
    /// Per node: when the newest speed it answered was sent [µs since `start`] (a prediction in
    /// flight from a killed process answers a speed sent before its restart).
    pub answered_sent_us: Vec<AtomicU64>,
    /// When to stop publishing [µs since `start`]; `u64::MAX` until the main thread knows.
    pub stop_at: AtomicU64,
    /// Time after `stop_at` to wait for late predictions [µs].
    pub drain_us: u64,
    pub start: Instant,
}

impl Shared {
    pub fn now_us(&self) -> u64 {
        self.start.elapsed().as_micros() as u64
    }
}

/// Everything measured for one node.
#[derive(Default)]
pub struct Record {
    /// Send time of sample `seq` [s since start]; NaN: never sent.
    pub send: Vec<f64>,
    /// Latency of the prediction that answered sample `seq` [ms]; NaN: none arrived.
    pub lat: Vec<f32>,
    /// Predictions that named no sample sent (or one already answered).
    pub unmatched: u64,
    /// Predictions flagged out of the surrogate's range.
    pub out_of_range: u64,
    /// Predictions on which the alarm was armed (the alarm path ran on the measurement).
    pub armed: u64,
    /// Mean of the last prediction [m]: fed back as the measured amplitude (inside the band).
    pub last_mean: f64,
}

struct Io {
    speed: Publisher<Float64>,
    measured: Publisher<Float64>,
    prediction: Subscription<Prediction>,
}

/// Runs one driver thread's Context for `targets` until `shared.stop_at` + drain; returns one
/// record per target, in order.
pub fn run(
    thread: usize,
    domain: u16,
    targets: Vec<Target>,
    shared: Arc<Shared>,
) -> anyhow::Result<Vec<Record>> {
    let ctx = host::context(&RosEnv {
        domain_id: domain,
        discovery_range: DiscoveryRange::Localhost,
        static_peers: Vec::new(),
    })?;
    let mut node = ctx
        .new_node(
            NodeName::new("/", &format!("fleet_driver_{thread}"))?,
            NodeOptions::new().enable_rosout(false),
        )
        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
    let q = host::reliable_qos(1000);
    let mut ios = Vec::new();
    for t in &targets {
        let topic = |name: &str, ty| {
            node.create_topic(&Name::parse(&format!("{}/{name}", t.ns))?, ty, &q)
                .map_err(|e| anyhow::anyhow!("{e:?}"))
        };
        let ts = topic("shaft_speed", types::float64())?;
        let tm = topic("vibration/measured", types::float64())?;
        let tp = topic("gearbox_monitor/prediction", types::ours("Prediction"))?;
        let e = |e| anyhow::anyhow!("{e:?}");
        ios.push(Io {
            speed: node.create_publisher(&ts, Some(q.clone())).map_err(e)?,
            measured: node.create_publisher(&tm, Some(q.clone())).map_err(e)?,
            prediction: node.create_subscription(&tp, Some(q.clone())).map_err(e)?,
        });
    }
    let records: Rc<Vec<RefCell<Record>>> = Rc::new(
        targets
            .iter()
            .map(|t| {
                RefCell::new(Record {
                    send: vec![f64::NAN; t.capacity],
                    lat: vec![f32::NAN; t.capacity],
                    last_mean: 1e-6,
                    ..Record::default()
                })
            })
            .collect(),
    );
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()?;
    let local = tokio::task::LocalSet::new();
    let ios = Rc::new(ios);
    for (k, t) in targets.iter().enumerate() {
        local.spawn_local(publish(
            k,
            t.clone(),
            ios.clone(),
            records.clone(),
            shared.clone(),
        ));
        local.spawn_local(receive(
            k,
            t.index,
            ios.clone(),
            records.clone(),
            shared.clone(),
        ));
    }
    let sh = shared.clone();
    local.block_on(&rt, async move {
        loop {
            tokio::time::sleep(Duration::from_millis(50)).await;
            let stop = sh.stop_at.load(Ordering::SeqCst);
            if stop != u64::MAX && sh.now_us() >= stop.saturating_add(sh.drain_us) {
                break;
            }
        }
    });
    drop(local); // ends the tasks, releasing their handles on the records
    tell_unanswered(&ctx, &targets, &ios, &shared);
    drop(ios);
    let records = Rc::try_unwrap(records)
        .map_err(|_| anyhow::anyhow!("records still shared"))?
        .into_iter()
        .map(RefCell::into_inner)
        .collect();
    Ok(records)
}

/// Feeds node `k` at its rate: speed sample `seq`, then the measured amplitude.
async fn publish(
    k: usize,
    t: Target,
    ios: Rc<Vec<Io>>,
    records: Rc<Vec<RefCell<Record>>>,
    shared: Arc<Shared>,
) {
    let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / t.rate));
    tick.set_missed_tick_behavior(MissedTickBehavior::Skip);
    let io = &ios[k];
    for seq in 0..t.capacity {
        tick.tick().await;
        if shared.now_us() >= shared.stop_at.load(Ordering::SeqCst) {
            return;
        }
        let at = shared.start.elapsed().as_secs_f64();
        let mean = {
            let mut r = records[k].borrow_mut();
            r.send[seq] = at;
            r.last_mean
        };
        let data = BASE + seq as f64 * STEP;
        let _ = io.speed.publish(Float64 { data });
        let _ = io.measured.publish(Float64 { data: mean });
    }
}

/// Takes node `k`'s predictions as they arrive and times them against their samples.
async fn receive(
    k: usize,
    index: usize,
    ios: Rc<Vec<Io>>,
    records: Rc<Vec<RefCell<Record>>>,
    shared: Arc<Shared>,
) {
    let mut stream = std::pin::pin!(ios[k].prediction.async_stream());
    while let Some(r) = stream.next().await {
        let Ok((p, _)) = r else { continue };
        let now = shared.start.elapsed().as_secs_f64();
        let mut r = records[k].borrow_mut();
        let seq = ((p.shaft_speed - BASE) / STEP).round();
        let ok = seq >= 0.0
            && (seq as usize) < r.send.len()
            && r.send[seq as usize].is_finite()
            && r.lat[seq as usize].is_nan();
        if !ok {
            r.unmatched += 1;
            continue;
        }
        let seq = seq as usize;
        r.lat[seq] = ((now - r.send[seq]) * 1e3) as f32;
        if !p.in_range {
            r.out_of_range += 1;
        }
        if p.alarm_armed {
            r.armed += 1;
        }
        if p.mean.is_finite() && p.mean > 0.0 {
            r.last_mean = p.mean;
        }
        shared.answered[index].store(true, Ordering::SeqCst);
        shared.answered_sent_us[index].fetch_max((r.send[seq] * 1e6) as u64, Ordering::SeqCst);
    }
}

/// For each target that never answered: whether this Context's discovery knows the node's
/// `shaft_speed` reader and `prediction` writer (unknown: their announcements never arrived or
/// were never processed; known: they were not matched), and whether this driver's speed writer
/// and prediction reader are matched with them (both matched: the other side is silent).
fn tell_unanswered(ctx: &ros2_client::Context, targets: &[Target], ios: &[Io], shared: &Shared) {
    use ros2_client::dds::rustdds::RTPSEntity;
    let silent: Vec<(&Target, &Io)> = targets
        .iter()
        .zip(ios)
        .filter(|(t, _)| !shared.answered[t.index].load(Ordering::SeqCst))
        .collect();
    if silent.is_empty() {
        return;
    }
    let dp = ctx.domain_participant();
    let me = dp.guid().prefix;
    let readers = dp.discovered_readers();
    let writers = dp.discovered_writers();
    for (t, io) in silent {
        let speed = format!("rt{}/shaft_speed", t.ns);
        let prediction = format!("rt{}/gearbox_monitor/prediction", t.ns);
        let reader = readers.iter().any(|r| {
            *r.subscription_topic_data.topic_name() == speed
                && r.reader_proxy.remote_reader_guid.prefix != me
        });
        let writer = writers.iter().any(|w| {
            *w.publication_topic_data.topic_name() == prediction
                && w.writer_proxy.remote_writer_guid.prefix != me
        });
        // Matched: the driver's event loop took what its discovery found.
        let matched = io.speed.matched_readers().iter().any(|g| g.prefix != me);
        let heard = io
            .prediction
            .matched_writers()
            .iter()
            .any(|g| g.prefix != me);
        eprintln!(
            "fleet: {} never answered; this driver's discovery knows its shaft_speed reader: {reader}, its prediction writer: {writer}; its speed writer is matched with a reader: {matched}; its prediction reader with a writer: {heard}",
            t.ns
        );
    }
}
