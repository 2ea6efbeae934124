//! Order tracking of a synthetic run-up, written out for an independent check
//! (`tests/interop/order.sh` runs this, then `tests/interop/order_check.py` with numpy).
//!
//! `cargo run --release --no-default-features --example order_track -- OUTDIR`
//!
//! The signal of `tests/it/signal.rs` (`cot_agrees_with_time_domain_least_squares…`): 5600 → 6100
//! r/min in 40 s at 25.6 kHz, 1X 1.0 / 2X 0.4 / 46X 0.25 with phases 0.3 / −1.2 / 2.0 rad, 20 dB
//! SNR, seed 7; tracked with the keyphasor, N = 256, R = 128, 50 % overlap, Hann, windowed sinc.
//! Writes into OUTDIR:
//! - `signal.csv`: `t_s,x` (1,024,000 rows);
//! - `pulses.csv`: `t_s`, the keyphasor pulses (θ = 2πk at row k);
//! - `truth.csv`: `order,amplitude,phase_rad`;
//! - `orders.csv`: `start_s,end_s,centre_s,speed_rad_s,order,amplitude,phase_rad`, one row per
//!   block and order.

use std::error::Error;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use gearbox_monitor::signal::{
    Amplitude, Component, OrderTracker, Reference, SpeedProfile, Synth, TrackerConfig,
};
use gearbox_monitor::units::rpm;
use rand::rngs::StdRng;
use rand::SeedableRng;

const TRUTH: [(f64, f64, f64); 3] = [(1.0, 1.0, 0.3), (2.0, 0.4, -1.2), (46.0, 0.25, 2.0)];

fn create(dir: &Path, name: &str, header: &str) -> Result<BufWriter<File>, Box<dyn Error>> {
    let mut w = BufWriter::new(File::create(dir.join(name))?);
    writeln!(w, "{header}")?;
    Ok(w)
}

fn main() -> Result<(), Box<dyn Error>> {
    let dir: PathBuf = std::env::args_os()
        .nth(1)
        .ok_or("usage: order_track OUTDIR")?
        .into();
    std::fs::create_dir_all(&dir)?;
    let synth = Synth {
        profile: SpeedProfile::Ramp {
            from: rpm(5600.0),
            to: rpm(6100.0),
            duration: 40.0,
        },
        start_angle: 0.7,
        components: TRUTH
            .iter()
            .map(|&(order, a, phase)| Component {
                order,
                amplitude: Amplitude::Constant(a),
                phase,
            })
            .collect(),
        sample_rate: 25_600.0,
        duration: 40.0,
        snr_db: Some(20.0),
        speed_rate: 100.0,
    };
    let rec = synth.generate(&mut StdRng::seed_from_u64(7))?;
    let mut tracker = OrderTracker::new(TrackerConfig {
        orders: TRUTH.iter().map(|t| t.0).collect(),
        revolutions_per_block: 128,
        reference: Reference::Keyphasor,
        ..TrackerConfig::default()
    })?;
    // 100 ms waveform messages; the keyphasor pulses up to each message's end after it.
    let fs = rec.sample_rate;
    let m = (0.1 * fs) as usize;
    let mut p = 0;
    for (i, chunk) in rec.samples.chunks(m).enumerate() {
        let t0 = (i * m) as f64 / fs;
        tracker.push_waveform(t0, fs, chunk)?;
        let end = t0 + chunk.len() as f64 / fs;
        while p < rec.pulses.len() && rec.pulses[p] < end {
            tracker.push_pulse(rec.pulses[p])?;
            p += 1;
        }
    }
    let estimates = tracker.take_estimates();
    for n in tracker.take_notices() {
        eprintln!("notice: {n}");
    }

    let mut w = create(&dir, "signal.csv", "t_s,x")?;
    for (i, x) in rec.samples.iter().enumerate() {
        writeln!(w, "{},{x}", i as f64 / fs)?;
    }
    w.flush()?;
    let mut w = create(&dir, "pulses.csv", "t_s")?;
    for t in &rec.pulses {
        writeln!(w, "{t}")?;
    }
    w.flush()?;
    let mut w = create(&dir, "truth.csv", "order,amplitude,phase_rad")?;
    for (k, a, ph) in TRUTH {
        writeln!(w, "{k},{a},{ph}")?;
    }
    w.flush()?;
    let mut w = create(
        &dir,
        "orders.csv",
        "start_s,end_s,centre_s,speed_rad_s,order,amplitude,phase_rad",
    )?;
    for e in &estimates {
        let phase = e.phase.ok_or("a keyphasor estimate without phase")?;
        writeln!(
            w,
            "{},{},{},{},{},{},{phase}",
            e.start, e.end, e.time, e.speed, e.order, e.amplitude
        )?;
    }
    w.flush()?;
    println!(
        "order_track: {} samples, {} pulses, {} blocks × {} orders (noise σ {:.4}) → {}",
        rec.samples.len(),
        rec.pulses.len(),
        estimates.len() / TRUTH.len(),
        TRUTH.len(),
        rec.noise_std,
        dir.display()
    );
    Ok(())
}
