//! The rotor as a model of the uncertainty engine.

use faer::Mat;
use gearbox_monitor::config::Config;
use gearbox_monitor::model::assembly::{Dof, Rotor};
use gearbox_monitor::response::{DirectSolver, Excitation, LowRankSweep, ParametricSystem, Scales};
use gearbox_monitor::surrogate::{RotorResponseModel, UncertainParameter};
use gearbox_monitor::units;
use gearbox_monitor::uq::Model;

#[test]
fn rotor_model_rows_are_direct_solves_of_their_scales() {
    let cfg = Config::default_builtin();
    let rotor = Rotor::from_config(&cfg.model).unwrap();
    let sys = ParametricSystem::from_rotor(&rotor, (&cfg.model.mesh.damping).into());
    let exc = Excitation::TransmissionError {
        amplitude: 1e-5,
        order: 1.0,
    };
    let out = rotor.dof(rotor.monitored.node, Dof::X);
    let speeds = [units::rpm(5600.0), units::rpm(5929.0)];
    let sweep = LowRankSweep::new(&sys, &exc, &speeds, &[out]).unwrap();
    let params = [
        UncertainParameter::BearingDamping,
        UncertainParameter::MeshStiffness,
    ];
    let model = RotorResponseModel::new(&sweep, 0, &params);
    assert_eq!((model.n_inputs(), model.n_outputs()), (2, 2));
    let x = Mat::from_fn(3, 2, |i, j| [[0.9, 1.1], [1.15, 0.85], [1.0, 1.0]][i][j]);
    let y = model.evaluate(x.as_ref()).unwrap();
    let direct = DirectSolver::new(&sys, exc).unwrap();
    for i in 0..3 {
        // Inputs in the order given: damping first, then mesh stiffness.
        let scales = Scales::uniform(x[(i, 1)], 1.0, x[(i, 0)], 4);
        for (j, &w) in speeds.iter().enumerate() {
            let a = direct.solve(w, &scales, &[out]).unwrap()[0].norm();
            assert!((y[(i, j)] - a).abs() <= 1e-9 * a, "row {i} speed {j}");
        }
    }
}

// ---- The speed-indexed surrogate (RotorBandBuilder) ----

use std::sync::OnceLock;

use gearbox_monitor::surrogate::{
    intervals, BandPoint, BandTable, RotorBandBuilder, SpeedSurrogate,
};
use gearbox_monitor::uq::{build_pce, IntervalShape};
use rand::rngs::StdRng;
use rand::SeedableRng;

/// The built-in configuration's builder and its surrogate for the configured intervals, built once.
fn built() -> &'static (RotorBandBuilder, SpeedSurrogate) {
    static B: OnceLock<(RotorBandBuilder, SpeedSurrogate)> = OnceLock::new();
    B.get_or_init(|| {
        let b = RotorBandBuilder::from_config(&Config::default_builtin()).unwrap();
        let s = b.build(&b.configured()).unwrap();
        (b, s)
    })
}

fn close(a: &BandPoint, e: &BandPoint, rel: f64) -> bool {
    [
        (a.mean, e.mean),
        (a.std, e.std),
        (a.lower, e.lower),
        (a.upper, e.upper),
    ]
    .iter()
    .all(|(a, e)| (a - e).abs() <= rel * e.abs())
}

#[test]
fn band_at_a_grid_speed_is_build_pce_on_that_speed_alone() {
    let (b, s) = built();
    let cfg = Config::default_builtin();
    let opts = b.options();
    let inputs: Vec<_> = b
        .configured()
        .iter()
        .map(|p| p.input(IntervalShape::Uniform).unwrap())
        .collect();
    let grid = s.table.speeds();
    for &k in &[0, grid.len() / 3, grid.len() - 2] {
        let w = grid[k];
        // An independent path: a one-speed LowRankSweep through the adapter the CLI uses.
        let sweep = LowRankSweep::new(b.system(), b.excitation(), &[w], &[b.output_dof()]).unwrap();
        let model = RotorResponseModel::new(&sweep, 0, &UncertainParameter::ALL);
        let mut rng = StdRng::seed_from_u64(cfg.surrogate.seed);
        let pce = build_pce(&model, &inputs, &opts.pce, &mut rng).unwrap();
        let bounds = pce.interval_bounds();
        let alone = BandPoint {
            mean: pce.mean()[0],
            std: pce.std()[0],
            lower: bounds.lower[0],
            upper: bounds.upper[0],
        };
        let q = s.query(w).unwrap();
        assert!(close(&q, &alone, 1e-9), "{w} rad/s: {q:?} vs {alone:?}");
        assert!(close(&s.table.points()[k], &alone, 1e-9));
    }
}

#[test]
fn interpolation_between_grid_speeds_meets_the_tolerance() {
    let (b, s) = built();
    let tol = b.options().refine.tolerance;
    assert!(s.converged, "worst midpoint error {}", s.worst_error);
    let g = s.table.speeds();
    // Every interval's midpoint (where the refinement judged it) and its quarter points (never
    // looked at), against a fresh PCE at exactly those speeds.
    let mids: Vec<f64> = g.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let quarters: Vec<f64> = g
        .windows(2)
        .flat_map(|w| [0.75 * w[0] + 0.25 * w[1], 0.25 * w[0] + 0.75 * w[1]])
        .collect();
    let params = b.configured();
    for (speeds, allowed) in [(&mids, tol), (&quarters, tol)] {
        let fresh = b.bands_at(speeds, &params).unwrap();
        let worst = speeds
            .iter()
            .zip(&fresh)
            .map(|(&w, f)| (s.query(w).unwrap().relative_error(f), w))
            .fold((0.0, 0.0), |a, e| if e.0 > a.0 { e } else { a });
        assert!(
            worst.0 <= allowed,
            "worst error {} at {:.1} r/min (tolerance {allowed})",
            worst.0,
            units::to_rpm(worst.1)
        );
    }
}

#[test]
fn refinement_adds_speeds_where_the_uniform_grid_errs_and_only_there() {
    // The initial uniform grid, judged directly: fresh PCE bands at its midpoints against its
    // interpolant. The refined grid must be dense where that error is worst (the sharpest bend of
    // the response, near the 13–14 thousand r/min resonance) and untouched where it is tiny.
    let (b, s) = built();
    let cfg = Config::default_builtin();
    let tol = b.options().refine.tolerance;
    let (lo, hi) = b.options().speed_range;
    let uniform = gearbox_monitor::surrogate::grid::linspace(lo, hi, cfg.surrogate.initial_count);
    let p = b.configured();
    let table =
        BandTable::new(uniform.clone(), b.bands_at(&uniform, &p).unwrap(), s.kind()).unwrap();
    let mids: Vec<f64> = uniform.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let errors: Vec<f64> = mids
        .iter()
        .zip(b.bands_at(&mids, &p).unwrap())
        .map(|(&m, f)| table.query(m).unwrap().relative_error(&f))
        .collect();
    let g = s.table.speeds();
    let inside = |k: usize| {
        g.iter()
            .filter(|&&w| w > uniform[k] && w < uniform[k + 1])
            .count()
    };
    let worst = (0..errors.len())
        .max_by(|&i, &j| errors[i].total_cmp(&errors[j]))
        .unwrap();
    assert!(
        errors[worst] > tol,
        "the uniform grid is already good enough"
    );
    assert!(
        inside(worst) >= 3,
        "worst uniform interval {:.0}–{:.0} r/min (error {:.3}) got {} extra speeds",
        units::to_rpm(uniform[worst]),
        units::to_rpm(uniform[worst + 1]),
        errors[worst],
        inside(worst)
    );
    for (k, &e) in errors.iter().enumerate() {
        if e < 0.1 * tol
            && (k == 0 || errors[k - 1] < 0.1 * tol)
            && errors.get(k + 1).is_none_or(|&n| n < 0.1 * tol)
        {
            assert_eq!(inside(k), 0, "interval {k} (error {e:.2e}) was refined");
        }
    }
}

#[test]
fn out_of_range_speeds_are_flagged_not_extrapolated() {
    use gearbox_monitor::node::band::BandModelBuilder;
    use gearbox_monitor::node::NodeSettings;
    let (b, s) = built();
    let (lo, hi) = s.table.range();
    assert!(s.query(lo).is_some() && s.query(hi).is_some());
    for w in [
        0.0,
        lo * (1.0 - 1e-9),
        hi * (1.0 + 1e-9),
        1e5,
        f64::NAN,
        -1.0,
    ] {
        assert!(s.query(w).is_none(), "{w}");
    }
    // Through the node's trait: in_range = false and no numbers.
    let m = BandModelBuilder::build(b, &NodeSettings::default().uncertain_params(), 7).unwrap();
    assert_eq!(m.id(), 7);
    let out = m.predict(hi * 1.01);
    assert!(!out.in_range && out.upper.is_nan());
    let inside = m.predict(0.5 * (lo + hi));
    assert!(inside.in_range && inside.lower <= inside.mean && inside.mean <= inside.upper);
}

#[test]
fn interval_bounds_enclose_direct_low_rank_solves_over_the_box() {
    // The PCE band against brute force: the low-rank solve (equal to the direct solve) on a
    // 7×7×7 grid of the parameter box, at a few speeds.
    let (b, s) = built();
    let p = b.configured();
    let g = s.table.speeds();
    let speeds = [g[5], g[g.len() / 2], g[g.len() - 4]];
    let points = b.points_at(&speeds).unwrap();
    let grid = |i: usize, k: usize| {
        let pk = p[k];
        pk.nominal * (1.0 + pk.deviation * (2.0 * i as f64 / 6.0 - 1.0))
    };
    for (w, pt) in speeds.iter().zip(&points) {
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for i in 0..7 {
            for j in 0..7 {
                for k in 0..7 {
                    let sc = Scales::uniform(grid(i, 0), grid(j, 1), grid(k, 2), 4);
                    let a = pt.solve(&sc)[0].norm();
                    lo = lo.min(a);
                    hi = hi.max(a);
                }
            }
        }
        let band = s.query(*w).unwrap();
        // The PCE's extremes are searched over the whole box, the brute force sees a grid of it:
        // the band may only be wider, and by little (a smooth response away from resonance).
        assert!(
            band.upper >= hi * (1.0 - 1e-3) && band.upper <= hi * 1.02,
            "{w}: upper {} vs {hi}",
            band.upper
        );
        assert!(
            band.lower <= lo * (1.0 + 1e-3) && band.lower >= lo * 0.98,
            "{w}: lower {} vs {lo}",
            band.lower
        );
    }
}

#[test]
fn a_new_interval_changes_the_band_where_it_should() {
    // Halving the bearing damping raises the peak; a narrower ξ narrows the band.
    let (b, s) = built();
    let mut p = b.configured();
    p[2].nominal = 0.5;
    let soft = b.build(&p).unwrap();
    let peak = |s: &SpeedSurrogate| s.table.points().iter().map(|b| b.upper).fold(0.0, f64::max);
    assert!(
        peak(&soft) > 1.2 * peak(s),
        "{} vs {}",
        peak(&soft),
        peak(s)
    );
    let narrow = b
        .build(&intervals((1.0, 0.02), (1.0, 0.02), (1.0, 0.02)))
        .unwrap();
    let w = s.table.speeds()[10];
    let (wide, thin) = (s.query(w).unwrap(), narrow.query(w).unwrap());
    assert!(thin.upper - thin.lower < 0.5 * (wide.upper - wide.lower));
}

#[test]
fn surrogate_and_node_sections_are_optional_and_checked() {
    use gearbox_monitor::config::DEFAULT_YAML;
    let cut = DEFAULT_YAML
        .find("\n# The speed-indexed surrogate")
        .unwrap();
    let c = Config::from_yaml_str(&DEFAULT_YAML[..cut]).unwrap();
    let d = Config::default_builtin();
    assert_eq!(c.node, d.node);
    assert_eq!(c.surrogate.initial_count, d.surrogate.initial_count);
    let with = |from: &str, to: &str| {
        assert!(DEFAULT_YAML.contains(from), "{from}");
        Config::from_yaml_str(&DEFAULT_YAML.replacen(from, to, 1))
            .unwrap_err()
            .to_string()
    };
    let e = with("tolerance: 0.005", "tolerance: -0.5");
    assert!(
        e.contains("surrogate.tolerance") && e.contains("-0.5"),
        "{e}"
    );
    let e = with(
        "bounds: interval",
        "bounds: { quantile: { lo: 0.9, hi: 0.1, draws: 1000 } }",
    );
    assert!(
        e.contains("surrogate.bounds.quantile") && e.contains("lo = 0.9"),
        "{e}"
    );
    let e = with("bounds: interval", "bounds: minmax");
    assert!(e.contains("minmax"), "{e}");
    let e = with(
        "mesh_stiffness: { scale: 1.0, deviation: 0.1 }",
        "mesh_stiffness: { scale: 1.0, deviation: 1.5 }",
    );
    assert!(
        e.contains("node.mesh_stiffness.deviation") && e.contains("1.5"),
        "{e}"
    );
}

#[test]
fn quantile_bounds_lie_inside_the_interval_bounds() {
    use gearbox_monitor::config::DEFAULT_YAML;
    use gearbox_monitor::uq::BoundKind;
    let yaml = DEFAULT_YAML
        .replacen(
            "bounds: interval",
            "bounds: { quantile: { lo: 0.05, hi: 0.95, draws: 2000 } }",
            1,
        )
        .replacen("initial_count: 60", "initial_count: 12", 1);
    let cfg = Config::from_yaml_str(&yaml).unwrap();
    let b = RotorBandBuilder::from_config(&cfg).unwrap();
    let s = b.build(&b.configured()).unwrap();
    assert_eq!(s.kind(), BoundKind::Quantile { lo: 0.05, hi: 0.95 });
    let (_, interval) = built();
    for (w, q) in s.table.speeds().iter().zip(s.table.points()) {
        let i = interval.query(*w).unwrap();
        // Same PCE per speed; the interval surrogate is interpolated here (tolerance 0.5 %).
        let slack = 1e-2 * i.upper;
        assert!(
            q.lower >= i.lower - slack && q.upper <= i.upper + slack,
            "{w}: {q:?} vs {i:?}"
        );
        assert!(q.lower < q.mean && q.mean < q.upper);
    }
}

#[test]
fn reciprocal_square_fit_agrees_with_the_amplitude_fit_away_from_sharp_peaks() {
    use gearbox_monitor::config::DEFAULT_YAML;
    let yaml = DEFAULT_YAML
        .replacen("fit: amplitude", "fit: reciprocal_square", 1)
        .replacen("initial_count: 60", "initial_count: 12", 1)
        .replacen("max_count: 400", "max_count: 12", 1);
    let cfg = Config::from_yaml_str(&yaml).unwrap();
    let b = RotorBandBuilder::from_config(&cfg).unwrap();
    let s = b.build(&b.configured()).unwrap();
    let (_, amp) = built();
    for (w, r) in s.table.speeds().iter().zip(s.table.points()) {
        let a = amp.query(*w).unwrap();
        // Two fits of the same response (plus 0.5 % interpolation, ~1 % sampling of the moments).
        for (x, y, what) in [
            (r.mean, a.mean, "mean"),
            (r.upper, a.upper, "upper"),
            (r.lower, a.lower, "lower"),
        ] {
            assert!((x - y).abs() <= 0.02 * y, "{w} rad/s {what}: {x} vs {y}");
        }
    }
}
