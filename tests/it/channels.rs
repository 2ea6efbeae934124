//! The tracked channels' surrogates (docs/design.md §Order tracking): each channel's band is that
//! of its order's load at its sensor, in its sensor's quantity, and its bounds agree with Monte
//! Carlo at every grid speed — near the mesh-order resonances too, thanks to the LOO-triggered
//! remedy, which the plain fit needs there (the study's stress case).

use faer::Mat;
use gearbox_monitor::config::surrogate::RemedyConfig;
use gearbox_monitor::config::tracking::ChannelConfig;
use gearbox_monitor::config::Config;
use gearbox_monitor::response::{DirectSolver, Excitation, Scales};
use gearbox_monitor::sample::Quantity;
use gearbox_monitor::surrogate::{
    BandPoint, FitReport, ParameterInterval, PointsModel, RotorBandBuilder, UncertainParameter,
};
use gearbox_monitor::units;
use gearbox_monitor::uq::Model;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

fn channel(cfg: &Config, name: &str) -> ChannelConfig {
    cfg.tracking
        .channels
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no channel {name}"))
        .clone()
}

fn known() -> ParameterInterval {
    ParameterInterval {
        parameter: UncertainParameter::Excitation,
        nominal: 1.0,
        deviation: 0.0,
    }
}

/// Monte Carlo min and max of the channel's quantity at each speed over the parameter box:
/// `n` uniform draws plus the 8 corners (where monotone responses take their extremes).
fn monte_carlo(
    b: &RotorBandBuilder,
    speeds: &[f64],
    box_: &[ParameterInterval; 3],
    n: usize,
    seed: u64,
) -> Vec<(f64, f64)> {
    let points = b.points_at(speeds).unwrap();
    let model = PointsModel::new(&points, b.system().supports.len());
    let mut rng = StdRng::seed_from_u64(seed);
    let corner = |i: usize, j: usize| if (i >> j) & 1 == 1 { 1.0 } else { -1.0 };
    let x = Mat::from_fn(n + 8, 3, |i, j| {
        let p = &box_[j];
        let u: f64 = if i < 8 {
            corner(i, j)
        } else {
            2.0 * rng.random::<f64>() - 1.0
        };
        p.nominal * (1.0 + p.deviation * u)
    });
    let y = model.evaluate(x.as_ref()).unwrap();
    speeds
        .iter()
        .enumerate()
        .map(|(k, &w)| {
            let f = b.quantity().factor(b.order() * w);
            let col = (0..y.nrows()).map(|i| y[(i, k)] * f);
            let (lo, hi) = col.fold((f64::INFINITY, 0.0_f64), |(a, c), v| (a.min(v), c.max(v)));
            (lo, hi)
        })
        .collect()
}

/// The worst relative difference of the band's bounds from Monte Carlo's over the speeds, and at
/// which speed [-, rad/s].
fn worst_bound_error(bands: &[BandPoint], mc: &[(f64, f64)], speeds: &[f64]) -> (f64, f64) {
    bands
        .iter()
        .zip(mc)
        .zip(speeds)
        .map(|((b, &(lo, hi)), &w)| {
            let e = ((b.lower - lo).abs() / lo).max((b.upper - hi).abs() / hi);
            (e, w)
        })
        .fold((0.0, f64::NAN), |a, x| if x.0 > a.0 { x } else { a })
}

#[test]
fn a_channel_band_is_its_sensors_quantity_of_its_orders_load() {
    let cfg = Config::default_builtin();
    let mesh = channel(&cfg, "mesh_x");
    let b = RotorBandBuilder::for_channel(&cfg, &mesh).unwrap();
    assert_eq!(b.quantity(), Quantity::Acceleration);
    assert_eq!(b.order(), 46.0);
    // The nominal band's mean at one speed is close to the direct solve of the nominal system at
    // the mesh order, times ω² (the mean of a ±10 % box is near the nominal response).
    let w = units::rpm(3000.0);
    let band = b.bands_at(&[w], &b.configured()).unwrap()[0];
    let exc = Excitation::TransmissionError {
        amplitude: 1e-6,
        order: 46.0,
    };
    let direct = DirectSolver::new(b.system(), exc).unwrap();
    let x = direct
        .solve(w, &Scales::nominal(4), &[b.output_dof()])
        .unwrap()[0]
        .norm();
    let a = x * (46.0 * w).powi(2);
    assert!(
        band.lower <= a && a <= band.upper,
        "nominal {a} outside [{}, {}]",
        band.lower,
        band.upper
    );
    assert!(
        (band.mean - a).abs() < 0.05 * a,
        "mean {} vs {a}",
        band.mean
    );
    // A channel whose order its `configured` load does not have is refused, naming the field.
    let mut wrong = channel(&cfg, "order1_x");
    wrong.order = 2.0;
    let e = RotorBandBuilder::for_channel(&cfg, &wrong)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("tracking.channels[order1_x].order") && e.contains("order 1"),
        "{e}"
    );
}

#[test]
fn every_channel_s_bounds_agree_with_monte_carlo_at_every_grid_speed() {
    let cfg = Config::default_builtin();
    for ch in &cfg.tracking.channels {
        let b = RotorBandBuilder::for_channel(&cfg, ch).unwrap();
        let s = b.build(&b.configured()).unwrap();
        let speeds = s.table.speeds().to_vec();
        let (bands, reports) = b
            .bands_with_report(&speeds, &b.configured(), &known())
            .unwrap();
        let mc = monte_carlo(&b, &speeds, &b.configured(), 4000, 7);
        let (worst, at) = worst_bound_error(&bands, &mc, &speeds);
        let remedied = reports.iter().filter(|r| r.remedied).count();
        eprintln!(
            "{}: {} grid speeds, remedy at {remedied}, worst bound vs MC {:.3} % at {:.0} r/min",
            ch.name,
            speeds.len(),
            100.0 * worst,
            units::to_rpm(at)
        );
        assert!(
            worst <= 0.01,
            "{}: bounds {:.2} % from Monte Carlo at {:.0} r/min",
            ch.name,
            100.0 * worst,
            units::to_rpm(at)
        );
    }
}

/// The study's stress case: mesh stiffness ±50 % sweeps the mesh-order resonance near 2271 r/min
/// across the box. The plain degree-6 fit misses Monte Carlo's bounds there; the LOO check flags
/// those speeds and the remedy brings every one within 1 %.
#[test]
fn the_remedy_repairs_the_mesh_order_fit_where_the_plain_fit_misses() {
    let mut cfg = Config::default_builtin();
    cfg.surrogate.speed_range_rpm.start = 1900.0;
    cfg.surrogate.speed_range_rpm.stop = 2700.0;
    cfg.surrogate.initial_count = 41;
    cfg.surrogate.max_count = 41;
    cfg.node.uncertain.mesh_stiffness.deviation = 0.5;
    let mesh = channel(&cfg, "mesh_x");
    let with = RotorBandBuilder::for_channel(&cfg, &mesh).unwrap();
    cfg.surrogate.remedy = RemedyConfig::None;
    let without = RotorBandBuilder::for_channel(&cfg, &mesh).unwrap();
    let speeds = with.base_grid().to_vec();
    let params = with.configured();
    let mc = monte_carlo(&with, &speeds, &params, 20_000, 11);
    let (plain, plain_reports) = without
        .bands_with_report(&speeds, &params, &known())
        .unwrap();
    let (fixed, reports) = with.bands_with_report(&speeds, &params, &known()).unwrap();
    let (plain_worst, _) = worst_bound_error(&plain, &mc, &speeds);
    let (fixed_worst, at) = worst_bound_error(&fixed, &mc, &speeds);
    let remedied: Vec<&FitReport> = reports.iter().filter(|r| r.remedied).collect();
    let worst_loo = plain_reports.iter().map(|r| r.loo).fold(0.0, f64::max);
    eprintln!(
        "stress: plain worst {:.2} % (LOO {worst_loo:.1e}), remedy at {} of {} speeds, worst {:.3} % at {:.0} r/min",
        100.0 * plain_worst,
        remedied.len(),
        speeds.len(),
        100.0 * fixed_worst,
        units::to_rpm(at)
    );
    assert!(
        plain_worst > 0.05,
        "the plain fit should miss: {plain_worst}"
    );
    assert!(!remedied.is_empty() && plain_reports.iter().all(|r| !r.remedied));
    assert!(remedied.iter().all(|r| r.final_loo < r.loo));
    assert!(fixed_worst <= 0.01, "remedied bounds {fixed_worst}");
}

/// A 1X channel driven by the configured transmission error and an unbalance together: its band
/// is that of |X_te + X_u|, the complex sum of the two responses, and agrees with Monte Carlo; an
/// unbalance on the gear shaft (1X of the gear = 46/93 of the pinion's) is refused for a 1X channel.
#[test]
fn a_channel_with_transmission_error_and_unbalance_sums_both_responses() {
    use gearbox_monitor::config::model::ShaftName;
    use gearbox_monitor::config::tracking::ChannelExcitation;
    let mut cfg = Config::default_builtin();
    cfg.surrogate.speed_range_rpm.start = 5000.0;
    cfg.surrogate.speed_range_rpm.stop = 7000.0;
    cfg.surrogate.initial_count = 21;
    let mut both = channel(&cfg, "order1_x");
    both.name = "both_x".into();
    both.excitation = ChannelExcitation::ConfiguredWithUnbalance {
        shaft: ShaftName::Pinion,
        z_mm: 1060.0,
        moment_g_mm: 2000.0,
        phase_deg: 30.0,
    };
    let b = RotorBandBuilder::for_channel(&cfg, &both).unwrap();
    let te_only = RotorBandBuilder::for_channel(&cfg, &channel(&cfg, "order1_x")).unwrap();
    let w = units::rpm(5929.0);
    let dof = b.output_dof();
    let nominal = Scales::nominal(4);
    let te = DirectSolver::new(b.system(), *b.excitation()).unwrap();
    let node = b.monitored_node();
    let u = DirectSolver::new(
        b.system(),
        Excitation::Unbalance {
            node,
            moment: 2000.0e-6,
            phase: 30f64.to_radians(),
        },
    )
    .unwrap();
    let sum = (te.solve(w, &nominal, &[dof]).unwrap()[0]
        + u.solve(w, &nominal, &[dof]).unwrap()[0])
        .norm();
    let te_alone = te.solve(w, &nominal, &[dof]).unwrap()[0].norm();
    // The model at the nominal scales: the points' sum equals the direct solves' sum.
    let points = b.points_at(&[w]).unwrap();
    let extra = b.extra_points_at(&[w]).unwrap().expect("a second load");
    let model = PointsModel::new(&points, 4).with_extra(Some(&extra));
    let y = model
        .evaluate(Mat::from_fn(1, 3, |_, _| 1.0).as_ref())
        .unwrap()[(0, 0)];
    assert!((y - sum).abs() <= 1e-9 * sum, "points {y} vs direct {sum}");
    assert!(
        (sum - te_alone).abs() > 0.05 * te_alone,
        "the unbalance matters here"
    );
    let band = b.bands_at(&[w], &b.configured()).unwrap()[0];
    let alone = te_only.bands_at(&[w], &te_only.configured()).unwrap()[0];
    assert!(
        band.lower <= sum
            && sum <= band.upper
            && (band.mean - alone.mean).abs() > 0.03 * alone.mean
    );
    // Against Monte Carlo at every grid speed of its surrogate.
    let s = b.build(&b.configured()).unwrap();
    let speeds = s.table.speeds().to_vec();
    let (bands, _) = b
        .bands_with_report(&speeds, &b.configured(), &known())
        .unwrap();
    let pts = b.points_at(&speeds).unwrap();
    let ext = b.extra_points_at(&speeds).unwrap().unwrap();
    let mc_model = PointsModel::new(&pts, 4).with_extra(Some(&ext));
    let mut rng = StdRng::seed_from_u64(3);
    let p = b.configured();
    let x = Mat::from_fn(4008, 3, |i, j| {
        let u: f64 = if i < 8 {
            if (i >> j) & 1 == 1 {
                1.0
            } else {
                -1.0
            }
        } else {
            2.0 * rng.random::<f64>() - 1.0
        };
        p[j].nominal * (1.0 + p[j].deviation * u)
    });
    let y = mc_model.evaluate(x.as_ref()).unwrap();
    let mc: Vec<(f64, f64)> = (0..speeds.len())
        .map(|k| {
            (0..y.nrows()).fold((f64::INFINITY, 0.0_f64), |(a, c), i| {
                (a.min(y[(i, k)]), c.max(y[(i, k)]))
            })
        })
        .collect();
    let (worst, at) = worst_bound_error(&bands, &mc, &speeds);
    eprintln!(
        "both_x: {} grid speeds, worst bound vs MC {:.3} % at {:.0} r/min",
        speeds.len(),
        100.0 * worst,
        units::to_rpm(at)
    );
    assert!(worst <= 0.01, "{worst}");
    // A gear-shaft unbalance is not at the pinion's 1X.
    let mut wrong = both.clone();
    wrong.excitation = ChannelExcitation::ConfiguredWithUnbalance {
        shaft: ShaftName::Gear,
        z_mm: 500.0,
        moment_g_mm: 2000.0,
        phase_deg: 0.0,
    };
    let e = RotorBandBuilder::for_channel(&cfg, &wrong)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("excitation.configured_with_unbalance") && e.contains("order"),
        "{e}"
    );
}
