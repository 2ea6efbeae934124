//! Configuration loading and validation: the default holds the paper's numbers; every bad input is
//! rejected with an error naming the field and the value.

use gearbox_monitor::config::{Config, ConfigError, DEFAULT_YAML};

fn with(from: &str, to: &str) -> String {
    assert!(
        DEFAULT_YAML.contains(from),
        "fixture `{from}` not in default.yaml"
    );
    DEFAULT_YAML.replacen(from, to, 1)
}

/// The error message must name the field and the offending value.
fn rejects(yaml: &str, field: &str, value: &str) {
    let e = Config::from_yaml_str(yaml).expect_err("must be rejected");
    let msg = e.to_string();
    assert!(msg.contains(field), "`{msg}` does not name `{field}`");
    assert!(msg.contains(value), "`{msg}` does not show `{value}`");
}

#[test]
fn default_holds_the_paper_tables() {
    let m = Config::default_builtin().model;
    assert_eq!(m.pinion.diameters_mm.len(), 15);
    assert_eq!(m.gear.diameters_mm.len(), 13);
    assert_eq!(m.pinion.lengths_mm.iter().sum::<f64>(), 1435.0);
    assert_eq!(m.gear.lengths_mm.iter().sum::<f64>(), 1972.0);
    assert_eq!((m.pinion.teeth, m.gear.teeth), (46, 93));
    assert_eq!(m.mesh.stiffness_n_per_mm, 2.28e7);
    assert_eq!(m.bearings.len(), 4);
    assert_eq!(m.material.youngs_modulus_gpa, 210.0);
    // c_xy := c_yx (Table 2's ×10⁵ typo, docs/design.md §Model).
    use gearbox_monitor::config::model::BearingCoefficientsConfig::Constant;
    let Constant(b1) = &m.bearings[0].coefficients else {
        panic!()
    };
    assert_eq!(b1.c_ns_per_mm.xy, -7.841e2);
    assert_eq!(b1.k_n_per_mm.yx, -1.093e5);
    let Constant(b3) = &m.bearings[2].coefficients else {
        panic!()
    };
    assert_eq!(b3.k_n_per_mm.yx, -8.701e5);
}

#[test]
fn rejects_bad_diameters_and_lengths() {
    let d = "diameters_mm: [410, 200, 240,";
    rejects(
        &with(d, "diameters_mm: [0, 200, 240,"),
        "model.pinion.diameters_mm[0]",
        "0",
    );
    rejects(
        &with(d, "diameters_mm: [-410, 200, 240,"),
        "model.pinion.diameters_mm[0]",
        "-410",
    );
    rejects(
        &with(d, "diameters_mm: [.nan, 200, 240,"),
        "model.pinion.diameters_mm[0]",
        "NaN",
    );
    rejects(
        &with("lengths_mm: [24, 313,", "lengths_mm: [24, -313,"),
        "model.gear.lengths_mm[1]",
        "-313",
    );
    rejects(
        &with("lengths_mm: [24, 313,", "lengths_mm: [24, .inf,"),
        "model.gear.lengths_mm[1]",
        "inf",
    );
    rejects(
        &with("lengths_mm: [24, 313,", "lengths_mm: [313,"),
        "model.gear.lengths_mm",
        "12 entries",
    );
    rejects(
        &with("max_element_length_mm: 100.0", "max_element_length_mm: 0"),
        "model.max_element_length_mm",
        "0",
    );
    rejects(
        &with("face_width_mm: 205.0", "face_width_mm: -1"),
        "model.pinion.face_width_mm",
        "-1",
    );
}

#[test]
fn rejects_non_finite_coefficients() {
    let k = "{ xx: 5.859e5, xy: 1.194e5,";
    rejects(
        &with(k, "{ xx: .nan, xy: 1.194e5,"),
        "model.bearings[0].coefficients.constant.k_n_per_mm.xx",
        "NaN",
    );
    rejects(
        &with("{ xx: 1.849e3,", "{ xx: -.inf,"),
        "model.bearings[2].coefficients.constant.c_ns_per_mm.xx",
        "-inf",
    );
    rejects(
        &with("stiffness_n_per_mm: 2.28e7", "stiffness_n_per_mm: .nan"),
        "model.mesh.stiffness_n_per_mm",
        "NaN",
    );
    rejects(
        &with("damping_ratio: 0.05", "damping_ratio: -0.05"),
        "model.mesh.damping.damping_ratio",
        "-0.05",
    );
    rejects(
        &with("youngs_modulus_gpa: 210.0", "youngs_modulus_gpa: .nan"),
        "model.material.youngs_modulus_gpa",
        "NaN",
    );
    rejects(
        &with("poisson_ratio: 0.3", "poisson_ratio: 0.7"),
        "model.material.poisson_ratio",
        "0.7",
    );
}

#[test]
fn rejects_positions_that_do_not_exist() {
    rejects(
        &with("z_mm: 161.5", "z_mm: 1500.0"),
        "model.bearings[0].z_mm",
        "1500",
    );
    rejects(
        &with("z_mm: 1299.0", "z_mm: -3"),
        "model.bearings[3].z_mm",
        "-3",
    );
    rejects(
        &with("z_mm: 1060.0", "z_mm: 2000"),
        "model.monitored.z_mm",
        "2000",
    );
    rejects(
        &with("helix_segments: [8, 10]", "helix_segments: [8, 16]"),
        "model.pinion.helix_segments[1]",
        "16",
    );
    // A shaft that does not exist.
    rejects(
        &with(
            "shaft: gear\n      z_mm: 180.5",
            "shaft: idler\n      z_mm: 180.5",
        ),
        "shaft",
        "idler",
    );
}

#[test]
fn rejects_unknown_keys_and_variants() {
    rejects(
        &with("poisson_ratio: 0.3", "poisson_ratio: 0.3\n    poisson: 0.3"),
        "unknown field",
        "poisson",
    );
    rejects(
        &with("model:\n", "model:\n  colour: red\n"),
        "unknown field",
        "colour",
    );
    rejects(
        &format!("{DEFAULT_YAML}\nresponse_x: 1\n"),
        "unknown field",
        "response_x",
    );
    rejects(
        &with("model: herringbone", "model: spur"),
        "unknown variant",
        "spur",
    );
    rejects(
        &with("pinion_rotation: ccw", "pinion_rotation: left"),
        "unknown variant",
        "left",
    );
}

#[test]
fn accepts_speed_tables_and_rejects_unsorted_ones() {
    let table = "coefficients:
        table:
          - { speed_rpm: 3000, k_n_per_mm: { xx: 5e5, xy: 1e5, yx: -1e5, yy: 8e5 }, c_ns_per_mm: { xx: 1e3, xy: -8e2, yx: -8e2, yy: 3e3 } }
          - { speed_rpm: 9000, k_n_per_mm: { xx: 6e5, xy: 1e5, yx: -1e5, yy: 9e5 }, c_ns_per_mm: { xx: 1e3, xy: -8e2, yx: -8e2, yy: 3e3 } }";
    // Bearing 2 gets a table; the others keep the constant Table 2 set.
    let yaml = with("coefficients: *pinion_bearing", table);
    let cfg = Config::from_yaml_str(&yaml).expect("table accepted");
    assert!(matches!(
        cfg.model.bearings[1].coefficients,
        gearbox_monitor::config::model::BearingCoefficientsConfig::Table(ref r) if r.len() == 2
    ));
    let bad = yaml.replacen("speed_rpm: 9000", "speed_rpm: 1000", 1);
    rejects(
        &bad,
        "model.bearings[1].coefficients.table[1].speed_rpm",
        "1000",
    );
    assert!(matches!(
        Config::from_yaml_str(&bad),
        Err(ConfigError::Invalid { .. })
    ));
}
