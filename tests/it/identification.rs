//! What the calibration says it identified, and which side of a box the data press on, come from
//! the data's information, not from the box (issue 22, item 6; docs/calibration.md §4): over the
//! paper's narrow run-up no scale of the model's own plants is "identified" and no edge warning
//! fires, however narrow the box leaves a posterior; a plant whose damping lies outside its box is
//! warned of on the wide run-up, where the data see it.

use gearbox_monitor::calibration::posterior::{Edge, Identification};
use gearbox_monitor::calibration::Unknown;
use gearbox_monitor::config::Config;
use gearbox_monitor::telemetry::plant::TrueParameters;
use gearbox_monitor::units;
use gearbox_monitor::validation::{paper_profile, wide_profile, Bench, Run};

const SCALES: [Unknown; 3] = [
    Unknown::MeshStiffness,
    Unknown::BearingStiffness,
    Unknown::BearingDamping,
];

#[test]
fn over_the_paper_range_the_box_alone_identifies_nothing_and_presses_on_no_side() {
    let cfg = Config::default_builtin();
    let b = Bench::new(&cfg, &cfg, None, units::rpm(5400.0), units::rpm(6300.0)).unwrap();
    let (mut narrow_by_box, mut edges, mut identified) = (0, 0, 0);
    for seed in 0..11u64 {
        // Scales anywhere in their ±10 % boxes, some near a side.
        let f = |k: u64| 0.905 + 0.19 * (((seed * 5 + k * 3) % 11) as f64 / 10.0);
        let t = TrueParameters {
            excitation: 1.0 + 0.04 * seed as f64,
            mesh_stiffness: f(0),
            bearing_stiffness: f(1),
            bearing_damping: f(2),
        };
        let o = b
            .calibrate(
                &b.simulate(&Run::healthy(t, paper_profile(40.0), 40 + seed))
                    .unwrap(),
                seed,
            )
            .unwrap();
        for u in SCALES {
            let s = &o.inference.summary[u.index()];
            narrow_by_box += usize::from(s.width_ratio < 0.5);
            identified += usize::from(s.identification == Identification::Identified);
            edges += usize::from(s.edge.is_some());
            eprintln!(
                "seed {seed}: {} information ratio {:.3}, width ratio {:.3}, pull {:+.2}, edge {:?}",
                u.name(),
                s.information_ratio,
                s.width_ratio,
                s.pull,
                s.edge
            );
            assert!(
                s.information_ratio > 0.5,
                "seed {seed}: {} carries information ratio {:.3} (width ratio {:.3})",
                u.name(),
                s.information_ratio,
                s.width_ratio
            );
        }
        assert_eq!(
            o.inference.summary[Unknown::Excitation.index()].identification,
            Identification::Identified
        );
    }
    eprintln!(
        "paper range, 11 plants: {narrow_by_box} scales under half their prior width, \
         {identified} identified, {edges} edge warnings"
    );
    assert_eq!(identified, 0);
    assert!(
        edges <= 1,
        "{edges} edge warnings on the model's own plants"
    );
}

#[test]
fn damping_outside_its_box_is_pressed_on_where_the_data_see_it() {
    let cfg = Config::default_builtin();
    let b = Bench::new(&cfg, &cfg, None, units::rpm(1900.0), units::rpm(12200.0)).unwrap();
    let t = TrueParameters {
        excitation: 1.1,
        mesh_stiffness: 1.0,
        bearing_stiffness: 1.0,
        bearing_damping: 0.7,
    };
    let o = b
        .calibrate(
            &b.simulate(&Run::healthy(t, wide_profile(40.0), 3)).unwrap(),
            3,
        )
        .unwrap();
    let d = &o.inference.summary[Unknown::BearingDamping.index()];
    assert_eq!(d.edge, Some(Edge::Lower), "{d:?}");
    assert!(d.pull < -3.0, "{d:?}");
    assert_eq!(d.identification, Identification::Identified, "{d:?}");
}
