//! The rotordynamic model: element matrices, closed-form beam frequencies, mesh kinematics,
//! gyroscopic splitting, reduced vs full modal analysis, mesh convergence.

use gearbox_monitor::config::Config;
use gearbox_monitor::model::element::ShaftElement;
use gearbox_monitor::model::material::Material;
use gearbox_monitor::model::{Dof, Rotor, ShaftId};
use nalgebra::{DMatrix, SVector};

fn steel() -> Material {
    Material {
        youngs_modulus: 210e9,
        poisson_ratio: 0.3,
        density: 7850.0,
    }
}

fn default_rotor() -> Rotor {
    Rotor::from_config(&Config::default_builtin().model).unwrap()
}

// ---------------------------------------------------------------- element matrices

fn elements() -> Vec<ShaftElement> {
    // Slender to stubby: φ from ~0.001 to > 1.
    [(0.5, 0.05), (0.1, 0.2), (0.02, 0.364), (0.04, 0.723)]
        .into_iter()
        .map(|(length, diameter)| ShaftElement {
            length,
            diameter,
            material: steel(),
        })
        .collect()
}

#[test]
fn element_matrices_symmetric_semidefinite_and_skew() {
    for e in elements() {
        let (m, k, g) = (e.mass(), e.stiffness(), e.gyroscopic());
        let scale = |a: &nalgebra::SMatrix<f64, 12, 12>| a.abs().max();
        assert!(
            (m - m.transpose()).abs().max() <= 1e-12 * scale(&m),
            "M symmetric"
        );
        assert!(
            (k - k.transpose()).abs().max() <= 1e-12 * scale(&k),
            "K symmetric"
        );
        assert!(
            (g + g.transpose()).abs().max() <= 1e-12 * scale(&g),
            "G skew"
        );
        assert!(scale(&g) > 0.0);
        // M positive definite; K positive semi-definite with exactly 6 rigid-body zeros.
        let em = m.symmetric_eigenvalues();
        assert!(em.min() > 0.0, "M eigenvalues {em}");
        let mut ek: Vec<f64> = k.symmetric_eigenvalues().iter().copied().collect();
        ek.sort_by(f64::total_cmp);
        let kmax = ek[11];
        assert!(ek[0] > -1e-10 * kmax, "K eigenvalues {ek:?}");
        assert!(ek[5].abs() < 1e-9 * kmax, "six rigid-body zeros: {ek:?}");
        assert!(ek[6] > 1e-7 * kmax, "only six: {ek:?}");
    }
}

#[test]
fn element_rigid_motions_follow_the_sign_convention() {
    for e in elements() {
        let (k, m, l) = (e.stiffness(), e.mass(), e.length);
        // Rotation about y: x = z·θ, θy = θ (dx/dz = +θy).
        let mut ry = SVector::<f64, 12>::zeros();
        ry[4] = 1.0;
        ry[10] = 1.0;
        ry[6] = l;
        // Rotation about x: y = −z·θ, θx = θ (dy/dz = −θx).
        let mut rx = SVector::<f64, 12>::zeros();
        rx[3] = 1.0;
        rx[9] = 1.0;
        rx[7] = -l;
        let kmax = k.abs().max();
        for v in [rx, ry] {
            assert!((k * v).abs().max() < 1e-9 * kmax * l, "{}", k * v);
        }
        // Translations carry the element mass ρAL, the torsional rigid rotation its polar inertia.
        for dof in [0, 1, 2] {
            let mut t = SVector::<f64, 12>::zeros();
            t[dof] = 1.0;
            t[6 + dof] = 1.0;
            let mt = (t.transpose() * m * t)[0];
            assert!((mt / e.mass_total() - 1.0).abs() < 1e-12, "dof {dof}: {mt}");
        }
        let mut tz = SVector::<f64, 12>::zeros();
        tz[5] = 1.0;
        tz[11] = 1.0;
        assert!(((tz.transpose() * m * tz)[0] / e.polar_inertia() - 1.0).abs() < 1e-12);
        // Rigid rotation about y: kinetic energy = m·(L²/3)·θ̇² /2 + rotary part ρIL (Timoshenko
        // consistent rotary mass integrates to ρIL for a uniform rotation).
        let rot = (ry.transpose() * m * ry)[0];
        let expect = e.mass_total() * l * l / 3.0 + e.material.density * e.second_moment() * l;
        assert!((rot / expect - 1.0).abs() < 1e-9, "{rot} vs {expect}");
    }
}

#[test]
fn rotor_total_mass_is_sum_of_segments() {
    let r = default_rotor();
    let cfg = Config::default_builtin().model;
    // Independent of the refinement: straight from Table 1.
    let seg_mass = |d: &[f64], l: &[f64]| -> f64 {
        d.iter()
            .zip(l)
            .map(|(d, l)| 7850.0 * std::f64::consts::PI * (d * 1e-3).powi(2) / 4.0 * l * 1e-3)
            .sum()
    };
    let expect = seg_mass(&cfg.pinion.diameters_mm, &cfg.pinion.lengths_mm)
        + seg_mass(&cfg.gear.diameters_mm, &cfg.gear.lengths_mm);
    for dir in [Dof::X, Dof::Y, Dof::Z] {
        let u: Vec<f64> = (0..r.ndof)
            .map(|i| if i % 6 == dir as usize { 1.0 } else { 0.0 })
            .collect();
        let mut mu = 0.0;
        for i in 0..r.ndof {
            for j in 0..r.ndof {
                mu += u[i] * r.mass[(i, j)] * u[j];
            }
        }
        assert!(
            (mu / expect - 1.0).abs() < 1e-10,
            "{dir:?}: {mu} vs {expect}"
        );
    }
    assert!((r.total_mass() / expect - 1.0).abs() < 1e-10);
}

// ---------------------------------------------------------------- uniform beam, closed form

/// Lowest generalized eigenvalues ω² of (K, M) by nalgebra (test-only, independent of faer) [rad²/s²].
fn eigen_omegas(k: &DMatrix<f64>, m: &DMatrix<f64>) -> Vec<f64> {
    let l = m.clone().cholesky().expect("M positive definite").l();
    let li = l.clone().try_inverse().unwrap();
    let a = &li * k * li.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let mut w: Vec<f64> = a
        .symmetric_eigenvalues()
        .iter()
        .map(|x| x.max(0.0).sqrt())
        .collect();
    w.sort_by(f64::total_cmp);
    w
}

/// x–z plane of a uniform beam of `n` elements, simply supported (x = 0 at both ends).
fn simply_supported_beam(length: f64, diameter: f64, n: usize) -> Vec<f64> {
    let e = ShaftElement {
        length: length / n as f64,
        diameter,
        material: steel(),
    };
    let (ke, me) = (e.stiffness(), e.mass());
    let plane = [0usize, 4, 6, 10]; // (x1, θy1, x2, θy2)
    let nd = 2 * (n + 1);
    let mut k = DMatrix::zeros(nd, nd);
    let mut m = DMatrix::zeros(nd, nd);
    for el in 0..n {
        for a in 0..4 {
            for b in 0..4 {
                k[(2 * el + a, 2 * el + b)] += ke[(plane[a], plane[b])];
                m[(2 * el + a, 2 * el + b)] += me[(plane[a], plane[b])];
            }
        }
    }
    let keep: Vec<usize> = (0..nd).filter(|&i| i != 0 && i != 2 * n).collect();
    let k = k.select_rows(&keep).select_columns(&keep);
    let m = m.select_rows(&keep).select_columns(&keep);
    eigen_omegas(&k, &m)
}

/// Timoshenko (shear + rotary inertia) simply-supported frequencies: the lower root of
/// (ρ²I/κG)ω⁴ − (ρA + ρIα²(1 + E/κG))ω² + EIα⁴ = 0, α = nπ/L [rad/s].
fn timoshenko_ss(length: f64, diameter: f64, mode: usize) -> f64 {
    let mat = steel();
    let (e, rho, kg) = (
        mat.youngs_modulus,
        mat.density,
        mat.shear_coefficient() * mat.shear_modulus(),
    );
    let a = std::f64::consts::PI * diameter * diameter / 4.0;
    let i = std::f64::consts::PI * diameter.powi(4) / 64.0;
    let al = mode as f64 * std::f64::consts::PI / length;
    let qa = rho * rho * i / kg;
    let qb = -(rho * a + rho * i * al * al * (1.0 + e / kg));
    let qc = e * i * al.powi(4);
    let disc = (qb * qb - 4.0 * qa * qc).sqrt();
    ((-qb - disc) / (2.0 * qa)).sqrt()
}

#[test]
fn uniform_beam_matches_timoshenko_closed_form() {
    // Stubby (L/d = 4: shear and rotary inertia matter) and slender (L/d = 40).
    for (length, diameter) in [(1.0, 0.25), (2.0, 0.05)] {
        let w = simply_supported_beam(length, diameter, 40);
        for mode in 1..=4 {
            let exact = timoshenko_ss(length, diameter, mode);
            let rel = (w[mode - 1] / exact - 1.0).abs();
            assert!(
                rel < 5e-3,
                "L/d {}: mode {mode}: {} vs {exact} ({rel:e})",
                length / diameter,
                w[mode - 1]
            );
        }
        // Euler–Bernoulli is the slender limit: within 1 % for L/d = 40, far off for L/d = 4.
        let eb = |n: f64| {
            let mat = steel();
            let a = std::f64::consts::PI * diameter * diameter / 4.0;
            let i = std::f64::consts::PI * diameter.powi(4) / 64.0;
            (n * std::f64::consts::PI / length).powi(2)
                * (mat.youngs_modulus * i / (mat.density * a)).sqrt()
        };
        let r = w[0] / eb(1.0);
        if length / diameter > 20.0 {
            assert!((r - 1.0).abs() < 0.01, "slender {r}");
        } else {
            assert!(
                r < 0.97,
                "stubby beam must be softer than Euler–Bernoulli: {r}"
            );
        }
    }
}

// ---------------------------------------------------------------- mesh kinematics

fn mesh_deflections(r: &Rotor, q: &[f64]) -> Vec<f64> {
    r.meshes.iter().map(|m| m.deflection(q)).collect()
}

#[test]
fn mesh_rigid_motions_give_zero_deflection() {
    let base = Config::default_builtin().model;
    for (angle, rotation) in [(90.0, "ccw"), (90.0, "cw"), (0.0, "ccw"), (217.0, "cw")] {
        for (model, contact) in [
            ("herringbone", "helix_centres"),
            ("single_helical", "helix_centres"),
            ("herringbone", "nearest"),
            ("single_helical", "nearest"),
        ] {
            let yaml = gearbox_monitor::config::DEFAULT_YAML
                .replace(
                    "centre_line_angle_deg: 90.0",
                    &format!("centre_line_angle_deg: {angle}"),
                )
                .replace(
                    "pinion_rotation: ccw",
                    &format!("pinion_rotation: {rotation}"),
                )
                .replace("model: herringbone", &format!("model: {model}"))
                .replace(
                    "contact_nodes: helix_centres",
                    &format!("contact_nodes: {contact}"),
                );
            let cfg = Config::from_yaml_str(&yaml).unwrap().model;
            assert_eq!(cfg.gear_pair.centre_line_angle_deg, angle);
            let r = Rotor::from_config(&cfg).unwrap();
            assert_eq!(r.meshes.len(), if model == "herringbone" { 2 } else { 1 });
            let ratio = base.pinion.teeth as f64 / base.gear.teeth as f64;
            // Rigid rotation: pinion θ, gear −θ·z_p/z_g about their own axes.
            let theta = 1e-3;
            let q: Vec<f64> = (0..r.ndof)
                .map(|i| match (r.nodes[i / 6].shaft, i % 6) {
                    (ShaftId::Pinion, 5) => theta,
                    (ShaftId::Gear, 5) => -theta * ratio,
                    _ => 0.0,
                })
                .collect();
            for d in mesh_deflections(&r, &q) {
                assert!(
                    d.abs() < 1e-15,
                    "{angle} {rotation} {model}: rotation δ = {d}"
                );
            }
            // The pinion turning alone compresses each mesh by its base-circle arc: δ = r_bp·cos β_b·θ,
            // positive (approach) when it turns in its own driving sense.
            let sense = if rotation == "ccw" { 1.0 } else { -1.0 };
            let q: Vec<f64> = (0..r.ndof)
                .map(|i| {
                    if r.nodes[i / 6].shaft == ShaftId::Pinion && i % 6 == 5 {
                        sense * theta
                    } else {
                        0.0
                    }
                })
                .collect();
            let expect = r.pair.base_radius(46) * r.pair.base_helix_angle().cos() * theta;
            for d in mesh_deflections(&r, &q) {
                assert!(
                    (d / expect - 1.0).abs() < 1e-12,
                    "pinion alone: {d} vs {expect}"
                );
            }
            // Common rigid translations.
            for dir in 0..3 {
                let q: Vec<f64> = (0..r.ndof)
                    .map(|i| if i % 6 == dir { 1e-4 } else { 0.0 })
                    .collect();
                for d in mesh_deflections(&r, &q) {
                    assert!(d.abs() < 1e-18, "translation {dir}: {d}");
                }
            }
            // V's translational part is a unit vector (the normal n).
            for m in &r.meshes {
                let n2: f64 = m.v[..3].iter().map(|x| x * x).sum();
                assert!((n2 - 1.0).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn default_line_of_action_is_mostly_along_x_and_helices_are_opposite() {
    let r = default_rotor();
    let (a, b) = (&r.meshes[0], &r.meshes[1]);
    assert!(a.v[0].abs() > 0.8 && a.v[1].abs() < 0.45, "{:?}", &a.v[..3]);
    assert_eq!(a.v[0], b.v[0]);
    assert_eq!(a.v[2], -b.v[2]);
    assert!((a.stiffness + b.stiffness - 2.28e10).abs() < 1.0);
}

// ---------------------------------------------------------------- modal analysis

use gearbox_monitor::model::modal::{analyse, analyse_full, ModalOptions, Whirl};
use gearbox_monitor::units;

/// Two independent disk rotors (the mesh is a negligible spring), isotropic undamped bearings.
fn disk_rotors_yaml() -> String {
    let bearing = "constant: { k_n_per_mm: { xx: 1.0e5, xy: 0, yx: 0, yy: 1.0e5 }, c_ns_per_mm: { xx: 0, xy: 0, yx: 0, yy: 0 } }";
    format!(
        "model:
  material: {{ youngs_modulus_gpa: 210, poisson_ratio: 0.3, density_kg_m3: 7850 }}
  shaft_damping_gamma_s: 0.0
  pinion: {{ teeth: 46, face_width_mm: 90, diameters_mm: [60, 400, 60, 400, 60], lengths_mm: [100, 40, 10, 40, 710], helix_segments: [2, 4] }}
  gear: {{ teeth: 93, face_width_mm: 90, diameters_mm: [60, 300, 60, 300, 60], lengths_mm: [100, 40, 10, 40, 710], helix_segments: [2, 4] }}
  gear_pair: {{ normal_module_mm: 7, normal_pressure_angle_deg: 25, helix_angle_deg: 23.38, centre_line_angle_deg: 90, pinion_rotation: ccw }}
  mesh: {{ model: herringbone, stiffness_n_per_mm: 1.0e-9, damping: {{ ns_per_mm: 0.0 }} }}
  bearings:
    - {{ name: b1, shaft: pinion, z_mm: 20, coefficients: {{ {bearing} }} }}
    - {{ name: b2, shaft: pinion, z_mm: 880, coefficients: {{ {bearing} }} }}
    - {{ name: b3, shaft: gear, z_mm: 20, coefficients: {{ {bearing} }} }}
    - {{ name: b4, shaft: gear, z_mm: 880, coefficients: {{ {bearing} }} }}
  monitored: {{ label: disk, shaft: pinion, z_mm: 120 }}
  max_element_length_mm: 50
"
    )
}

#[test]
fn gyroscopics_split_forward_up_and_backward_down_on_both_shafts() {
    let r = Rotor::from_config(&Config::from_yaml_str(&disk_rotors_yaml()).unwrap().model).unwrap();
    let at_rest = analyse(&r, 0.0).unwrap();
    let spinning = analyse(&r, units::rpm(12000.0)).unwrap();
    for shaft in [ShaftId::Pinion, ShaftId::Gear] {
        let on = |res: &gearbox_monitor::model::modal::ModalResult| -> Vec<(f64, Whirl)> {
            res.modes
                .iter()
                .filter(|m| r.nodes[m.dominant_node].shaft == shaft)
                .map(|m| (m.frequency(), m.whirl))
                .take(4)
                .collect()
        };
        let (rest, spin) = (on(&at_rest), on(&spinning));
        // At rest the isotropic rotor has double roots.
        assert!(
            (rest[0].0 / rest[1].0 - 1.0).abs() < 1e-4,
            "{shaft:?} at rest: {rest:?}"
        );
        // Spinning: the lowest pair splits, backward below, forward above the rest frequency.
        let f0 = rest[0].0;
        let bw = spin
            .iter()
            .find(|m| m.1 == Whirl::Backward)
            .expect("a backward mode");
        let fw = spin
            .iter()
            .find(|m| m.1 == Whirl::Forward)
            .expect("a forward mode");
        assert!(
            bw.0 < f0 * (1.0 - 1e-3),
            "{shaft:?}: backward {} vs rest {f0}",
            bw.0
        );
        assert!(
            fw.0 > f0 * (1.0 + 1e-3),
            "{shaft:?}: forward {} vs rest {f0}",
            fw.0
        );
        assert!(
            spin[0].1 == Whirl::Backward && spin[1].1 == Whirl::Forward,
            "{shaft:?}: {spin:?}"
        );
    }
}

#[test]
fn reduced_basis_matches_full_eigenproblem() {
    let r = default_rotor();
    for rpm in [1000.0, 6000.0, 12000.0] {
        let speed = units::rpm(rpm);
        let reduced = analyse(&r, speed).unwrap();
        let full = analyse_full(&r, speed, &ModalOptions::default()).unwrap();
        // The first 8 damped modes: eigenvalue to 0.2 % of |λ|, damping ratio to 0.005 — well inside
        // the bearing-coefficient uncertainty (±5–15 %) the model is used for. |Δλ|/|λ|, not Im λ:
        // Table 2's damping makes some modes nearly critical (ζ ≈ 0.98), where Im λ = |λ|√(1−ζ²)
        // amplifies any error in ζ and means little physically.
        assert!(reduced.modes.len() >= 8 && full.modes.len() >= 8);
        for (a, b) in reduced.modes.iter().zip(&full.modes).take(8) {
            let df = (a.eigenvalue - b.eigenvalue).norm() / b.eigenvalue.norm();
            let dz = (a.damping_ratio() - b.damping_ratio()).abs();
            assert!(
                df < 2e-3 && dz < 5e-3,
                "{rpm} r/min: reduced {} Hz ζ {} vs full {} Hz ζ {}",
                a.frequency_hz(),
                a.damping_ratio(),
                b.frequency_hz(),
                b.damping_ratio()
            );
        }
    }
}

#[test]
fn default_mesh_is_converged_for_the_first_eight_frequencies() {
    let cfg = Config::default_builtin().model;
    let mut fine = cfg.clone();
    fine.max_element_length_mm = cfg.max_element_length_mm / 2.0;
    let (a, b) = (
        Rotor::from_config(&cfg).unwrap(),
        Rotor::from_config(&fine).unwrap(),
    );
    assert!(b.ndof > a.ndof);
    for rpm in [0.0, 6000.0] {
        let fa = analyse(&a, units::rpm(rpm)).unwrap().frequencies();
        let fb = analyse(&b, units::rpm(rpm)).unwrap().frequencies();
        for i in 0..8 {
            let rel = (fa[i] / fb[i] - 1.0).abs();
            assert!(
                rel < 5e-3,
                "{rpm} r/min mode {i}: {} vs {} ({rel:e})",
                fa[i],
                fb[i]
            );
        }
    }
}

#[test]
fn monitored_point_stays_at_its_physical_position_under_refinement() {
    let cfg = Config::default_builtin().model;
    for max in [200.0, 100.0, 37.0] {
        let mut c = cfg.clone();
        c.max_element_length_mm = max;
        let r = Rotor::from_config(&c).unwrap();
        let n = r.nodes[r.monitored.node];
        assert_eq!(n.shaft, ShaftId::Pinion);
        assert!((n.z - 1.060).abs() < 1e-12, "{max}: {}", n.z);
        for b in &r.bearings {
            assert_eq!(r.dof(b.node, Dof::X), b.dofs[0]);
        }
        assert!(r.shaft_elements().all(|e| e.length <= max * 1e-3 + 1e-12));
    }
}

// ---------------------------------------------------------------- mode kinds and Campbell tracking

use gearbox_monitor::model::campbell::{campbell, CampbellOptions};
use gearbox_monitor::model::modal::ModeKind;

/// The decoupled disk rotors (no mesh to speak of): every mode is purely lateral, torsional or
/// axial, since the shaft mass couples none of them; the energy shares say so exactly.
#[test]
fn decoupled_modes_are_classified_purely_by_their_energy() {
    let r = Rotor::from_config(&Config::from_yaml_str(&disk_rotors_yaml()).unwrap().model).unwrap();
    let res = analyse_full(&r, units::rpm(3000.0), &ModalOptions::default()).unwrap();
    let mut seen = std::collections::BTreeSet::new();
    // The lowest 30 modes (up to tens of kHz); far above, the eigenvectors of near-coincident
    // modes of the two shafts mix at the level of the solver's accuracy.
    for m in res.modes.iter().take(30) {
        let s = m.shares;
        assert!(
            (s.lateral + s.torsional + s.axial - 1.0).abs() < 1e-9,
            "{s:?}"
        );
        let top = s.lateral.max(s.torsional).max(s.axial);
        assert!(top > 0.999, "{} Hz: {s:?}", m.frequency_hz());
        if m.kind() != ModeKind::Lateral {
            // No lateral motion: no whirl to call.
            assert_eq!(
                m.whirl,
                Whirl::Mixed,
                "{} Hz {:?}",
                m.frequency_hz(),
                m.kind()
            );
        }
        seen.insert(format!("{}", m.kind()));
    }
    assert!(
        seen.contains("lateral") && seen.contains("torsional") && seen.contains("axial"),
        "{seen:?}"
    );
}

/// Torsional and axial modes do not depend on speed (no gyroscopic term in twist or stretch): on
/// the decoupled rotors their Campbell curves must be flat and keep their kind at every speed. A
/// tracker that matched on x and y alone got 0/0 for them and filled their curves with whatever
/// mode was left.
#[test]
fn campbell_tracks_torsional_and_axial_modes_on_the_whole_shape() {
    let r = Rotor::from_config(&Config::from_yaml_str(&disk_rotors_yaml()).unwrap().model).unwrap();
    let speeds: Vec<f64> = (0..=12).map(|i| units::rpm(1000.0 * i as f64)).collect();
    let opts = CampbellOptions {
        tracked_modes: 24,
        ..CampbellOptions::default()
    };
    let c = campbell(&r, &speeds, &opts).unwrap();
    assert_eq!(speeds[0], 0.0, "a Campbell diagram starts at standstill");
    let mut flat = 0;
    for (i, curve) in c.curves.iter().enumerate() {
        let kind0 = curve.kind(0).unwrap();
        if kind0 == ModeKind::Lateral {
            continue;
        }
        for (k, speed) in speeds.iter().enumerate() {
            assert_eq!(curve.kind(k), Some(kind0), "curve {i} at speed {k}");
            let rel = (curve.frequency[k] / curve.frequency[0] - 1.0).abs();
            assert!(
                rel < 1e-6,
                "curve {i} ({kind0}): {} Hz at rest, {} Hz at {} r/min",
                units::to_hz(curve.frequency[0]),
                units::to_hz(curve.frequency[k]),
                units::to_rpm(*speed)
            );
        }
        flat += 1;
    }
    assert!(
        flat >= 2,
        "expected torsional/axial curves among the tracked modes"
    );
}

/// On the coupled default system, the tracked curves are continuous: the M-weighted MAC between
/// the shapes a curve picks at neighbouring speeds stays high, so no curve jumps to another mode.
#[test]
fn default_campbell_curves_keep_their_kind() {
    let r = default_rotor();
    let speeds: Vec<f64> = (0..=15).map(|i| units::rpm(1000.0 * i as f64)).collect();
    let c = campbell(&r, &speeds, &CampbellOptions::default()).unwrap();
    for (i, curve) in c.curves.iter().enumerate() {
        let kinds: Vec<_> = (0..speeds.len()).filter_map(|k| curve.kind(k)).collect();
        assert_eq!(kinds.len(), speeds.len(), "curve {i} lost its mode");
        let lateral = kinds.iter().filter(|k| **k == ModeKind::Lateral).count();
        assert!(
            lateral == 0 || lateral == kinds.len(),
            "curve {i} changes kind: {kinds:?}"
        );
    }
}

/// `mesh.contact_nodes: nearest` adds no node for the meshes: the node layout is the plain one
/// (segment boundaries, bearings, monitored point, refinement), as ROSS builds a shaft, and the
/// meshes attach at the nearest of those nodes through rigid arms. The physics barely moves: the
/// first eight frequencies stay within 3 % of the helix-centre model.
#[test]
fn meshes_can_attach_at_existing_nodes() {
    let yaml = gearbox_monitor::config::DEFAULT_YAML
        .replace("contact_nodes: helix_centres", "contact_nodes: nearest");
    assert!(yaml.contains("contact_nodes: nearest"));
    let cfg = Config::from_yaml_str(&yaml).unwrap().model;
    let plain = Rotor::from_config(&cfg).unwrap();
    let with_helix = default_rotor();
    // The helix centres and their midpoints are nodes of the default model only.
    let centre = |r: &Rotor, shaft: ShaftId, z_mm: f64| {
        r.nodes
            .iter()
            .any(|n| n.shaft == shaft && (n.z - units::mm(z_mm)).abs() < 1e-9)
    };
    // The pinion's helix centres, from the config's segments.
    let seg_centre = |lengths: &[f64], seg: usize| {
        let start: f64 = lengths[..seg - 1].iter().sum();
        start + 0.5 * lengths[seg - 1]
    };
    let p = &cfg.pinion;
    let zp = [
        seg_centre(&p.lengths_mm, p.helix_segments[0]),
        seg_centre(&p.lengths_mm, p.helix_segments[1]),
    ];
    for z in zp {
        assert!(
            centre(&with_helix, ShaftId::Pinion, z),
            "default: node at {z} mm"
        );
        assert!(
            !centre(&plain, ShaftId::Pinion, z),
            "nearest: no node at {z} mm"
        );
    }
    assert!(plain.nodes.len() < with_helix.nodes.len());
    assert_eq!(plain.meshes.len(), 2);
    let a = analyse(&plain, units::rpm(6000.0)).unwrap();
    let b = analyse(&with_helix, units::rpm(6000.0)).unwrap();
    for (x, y) in a.modes.iter().zip(&b.modes).take(8) {
        let d = (x.frequency() / y.frequency() - 1.0).abs();
        assert!(
            d < 0.03,
            "{} Hz vs {} Hz",
            x.frequency_hz(),
            y.frequency_hz()
        );
    }
}
