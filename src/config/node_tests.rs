//! Tests of the node's settings: parsing, validation, parameters.

use super::*;

#[test]
fn defaults_are_valid_and_round_trip_through_params() {
    let d = NodeSettings::default();
    d.validate().unwrap();
    let mut s = NodeSettings {
        hardware_id: "other".into(),
        ..Default::default()
    };
    s.alarm.absolute_limit = Some(1e-3);
    for (n, v) in d.to_params() {
        s.apply_param(&n, &v).unwrap();
    }
    // absolute_limit 0 means no cap: applying the defaults restores None.
    assert_eq!(s, d);
}

#[test]
fn config_section_yaml() {
    let s: NodeSettings = serde_yaml_ng::from_str(
        "hardware_id: gb-7\nspeed_unit: rpm\nalarm: {margin: 0.3, absolute_limit: 5.0e-5}\nuncertain: {mesh_stiffness: {scale: 1.1, deviation: 0.15}}\n",
    )
    .unwrap();
    assert_eq!(s.speed_unit, SpeedUnit::Rpm);
    assert_eq!(s.alarm.absolute_limit, Some(5e-5));
    assert_eq!(s.uncertain_params().mesh_stiffness.deviation, 0.15);
    assert_eq!(s.uncertain.bearing_damping, UncertainSetting::default());
    let e = serde_yaml_ng::from_str::<NodeSettings>("alarm: {margn: 0.3}").unwrap_err();
    assert!(e.to_string().contains("margn"), "{e}");
}

#[test]
fn commissioning_takes_yamls_off_and_refusals_speak_ros() {
    let mut s = NodeSettings::default();
    s.apply_param("calibration.commissioning", &ParamValue::Bool(true))
        .unwrap();
    assert_eq!(s.calibration.commissioning, Commissioning::Learn);
    s.apply_param("calibration.commissioning", &ParamValue::Bool(false))
        .unwrap();
    assert_eq!(s.calibration.commissioning, Commissioning::Off);
    let e = s
        .apply_param("alarm.margin", &ParamValue::String("abc".into()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("alarm.margin") && e.contains("= 'abc'"), "{e}");
    assert!(!e.contains("String("), "{e}");
    assert_eq!(ParamValue::Integer(1).type_name(), "integer");
    assert_eq!(ParamValue::Double(0.5).to_string(), "0.5");
    assert_eq!(
        ParamValue::StringArray(vec!["a".into()]).to_string(),
        "['a']"
    );
}

#[test]
fn apply_param_effects_and_refusals() {
    let mut s = NodeSettings::default();
    assert_eq!(
        s.apply_param("mesh_stiffness.deviation", &ParamValue::Double(0.15)),
        Ok(Effect::Rebuild)
    );
    assert_eq!(
        s.apply_param("alarm.margin", &ParamValue::Integer(1)),
        Ok(Effect::Immediate)
    );
    assert_eq!(s.alarm.margin, 1.0);
    let before = s.clone();
    let refusals = [
        (
            "bearing_damping.deviation",
            ParamValue::Double(1.0),
            "bearing_damping.deviation",
        ),
        (
            "bearing_stiffness.scale",
            ParamValue::Double(-1.0),
            "bearing_stiffness.scale",
        ),
        (
            "alarm.hysteresis",
            ParamValue::Double(1.5),
            "alarm.hysteresis",
        ),
        ("alarm.latching", ParamValue::Double(1.0), "a bool"),
        ("speed_unit", ParamValue::String("rps".into()), "rpm"),
        ("max_speed", ParamValue::Double(f64::NAN), "max_speed"),
        ("nonsense", ParamValue::Double(1.0), "known: hardware_id"),
        (
            "mesh_stiffness.nominal",
            ParamValue::Double(1.0),
            "mesh_stiffness.scale",
        ),
    ];
    for (n, v, needle) in refusals {
        let e = s.apply_param(n, &v).unwrap_err().to_string();
        assert!(e.contains(needle) && e.contains(n), "{n}: {e}");
        assert_eq!(s, before, "{n} must leave the settings unchanged");
    }
}

/// A failed rebuild's own change is taken back; a newer change to another parameter stays.
#[test]
fn a_failed_rebuild_takes_back_only_its_own_change() {
    let mut s = NodeSettings::default();
    let in_force = s.uncertain_params();
    let bad = ParamSetting {
        scale: 50.0,
        deviation: 0.1,
    };
    s.set_uncertain(UncertainParameter::BearingDamping, bad)
        .unwrap();
    let failed = s.uncertain_params();
    // A valid mesh-stiffness change arrives while the bad build runs.
    let mesh = ParamSetting {
        scale: 1.05,
        deviation: 0.1,
    };
    s.set_uncertain(UncertainParameter::MeshStiffness, mesh)
        .unwrap();
    let back = s.revert_failed(&failed, &in_force);
    assert_eq!(back, vec![UncertainParameter::BearingDamping]);
    let now = s.uncertain_params();
    assert_eq!(now.bearing_damping, in_force.bearing_damping);
    assert_eq!(now.mesh_stiffness, mesh);
    // Nothing left to take back.
    assert!(s.revert_failed(&failed, &in_force).is_empty());
}

/// The early warning's and the diagnosis's run-time parameters: set, checked against the range
/// the descriptor advertises and against their own rules, named with the value when refused.
#[test]
fn detection_and_diagnosis_parameters_set_and_refuse_with_the_name() {
    let mut s = NodeSettings::default();
    let year = s.detection.threshold();
    s.apply_param(
        "detection.false_alarm_interval",
        &ParamValue::Double(3600.0),
    )
    .unwrap();
    assert_eq!(s.detection.false_alarm_interval, 3600.0);
    assert!(
        s.detection.threshold() < year,
        "a shorter interval, a lower threshold"
    );
    s.apply_param("detection.enabled", &ParamValue::Bool(false))
        .unwrap();
    s.apply_param("diagnosis.update_interval", &ParamValue::Double(2.0))
        .unwrap();
    assert!(!s.detection.enabled && s.diagnosis.update_interval == 2.0);
    let e = s
        .apply_param("detection.coverage", &ParamValue::Double(1.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("detection.coverage") && e.contains('1'), "{e}");
    let e = s
        .apply_param("diagnosis.enabled", &ParamValue::Integer(1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("diagnosis.enabled") && e.contains("bool"), "{e}");
    assert_eq!(
        s.detection.coverage, 0.95,
        "a refused value leaves the setting"
    );
    let names: Vec<String> = s.to_params().into_iter().map(|(n, _)| n).collect();
    for n in [
        "detection.enabled",
        "detection.false_alarm_interval",
        "diagnosis.enabled",
    ] {
        assert!(names.iter().any(|x| x == n), "{n} not declared");
        assert!(
            crate::config::node_params::describe(n).is_some(),
            "{n} not described"
        );
    }
}
