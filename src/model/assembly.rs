//! The assembled gear-shaft-bearing system: both shafts, the tooth mesh(es) and the bearings.
//!
//! Global DOF = 6·node + local (docs/design.md §Model), pinion nodes first, then gear nodes. Both
//! shafts are parallel to z; each keeps its own axial coordinate (`Node::z`, from its left end) and
//! the gear shaft is shifted axially by [`Rotor::gear_axial_offset`] so that the midpoint between
//! its two helix centres faces the pinion's. The equation of motion at pinion speed Ω [rad/s] is
//! `M q̈ + (C(Ω) + Ω G) q̇ + K(Ω) q = f`.

use faer::Mat;
use nalgebra::SMatrix;

use super::bearing::{BearingCoefficients, BearingSupport};
use super::element::{Mat12, ShaftElement};
use super::gear::GearPair;
use super::material::Material;
use super::mesh::{equivalent_mass, Hand, MeshArrangement};
use super::shaft::{Segment, ShaftMesh};
use crate::config::model::{
    ContactNodes, MeshDampingConfig, MeshModel, ModelConfig, Rotation, ShaftConfig, ShaftName,
};
use crate::config::ConfigError;
use crate::units;

pub use super::mesh::MeshCoupling;

/// Which shaft a node belongs to.
pub type ShaftId = ShaftName;

/// Local DOF of a node, in the global order `[x, y, z, θx, θy, θz]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dof {
    /// Lateral x [m].
    X = 0,
    /// Lateral y [m].
    Y = 1,
    /// Axial z [m].
    Z = 2,
    /// Rotation about x [rad].
    ThetaX = 3,
    /// Rotation about y [rad].
    ThetaY = 4,
    /// Rotation about z (torsion) [rad].
    ThetaZ = 5,
}

/// A node of the global model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    /// Shaft carrying the node.
    pub shaft: ShaftId,
    /// Axial position from that shaft's left end [m].
    pub z: f64,
    /// Index of the node along its shaft (0 at the left end).
    pub index_on_shaft: usize,
}

/// The response point (the paper's "node 11").
#[derive(Debug, Clone, PartialEq)]
pub struct MonitoredPoint {
    /// Display label.
    pub label: String,
    /// Global node index.
    pub node: usize,
    /// Shaft carrying the point.
    pub shaft: ShaftId,
    /// Axial position from that shaft's left end [m].
    pub z: f64,
}

/// Why a model could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The configuration is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// The assembled rotor system.
#[derive(Debug, Clone)]
pub struct Rotor {
    /// 6 × total node count, both shafts, pinion nodes first.
    pub ndof: usize,
    /// Global node list.
    pub nodes: Vec<Node>,
    /// Consistent mass matrix [kg, kg·m²].
    pub mass: Mat<f64>,
    /// Shaft stiffness only [N/m, N·m/rad].
    pub shaft_stiffness: Mat<f64>,
    /// Proportional shaft damping γ·K_shaft [N·s/m].
    pub shaft_damping: Mat<f64>,
    /// Gyroscopic matrix per unit pinion speed, both shafts: s·(G_p − (z_p/z_g)·G_g), s = ±1 the pinion
    /// sense about +z (the gear spins the other way) [kg·m²].
    pub gyroscopic: Mat<f64>,
    /// Tooth meshes (two for herringbone, one for the single-helical option).
    pub meshes: Vec<MeshCoupling>,
    /// Journal bearings.
    pub bearings: Vec<BearingSupport>,
    /// The monitored point.
    pub monitored: MonitoredPoint,
    /// Gear-pair geometry.
    pub pair: GearPair,
    /// Transverse arrangement (centre line, pinion sense of rotation).
    pub arrangement: MeshArrangement,
    /// Refined pinion shaft.
    pub pinion_shaft: ShaftMesh,
    /// Refined gear shaft.
    pub gear_shaft: ShaftMesh,
    /// Axial position of the gear shaft's left end in the pinion's axial coordinate [m].
    pub gear_axial_offset: f64,
}

fn segments(s: &ShaftConfig) -> Vec<Segment> {
    s.diameters_mm
        .iter()
        .zip(&s.lengths_mm)
        .map(|(&d, &l)| Segment {
            diameter: units::mm(d),
            length: units::mm(l),
        })
        .collect()
}

/// Helix centres (left, right) and their midpoint on a shaft [m].
fn helix_positions(s: &ShaftConfig) -> [f64; 3] {
    let mut bounds = vec![0.0];
    for &l in &s.lengths_mm {
        bounds.push(bounds.last().unwrap() + units::mm(l));
    }
    let c = |seg: usize| 0.5 * (bounds[seg - 1] + bounds[seg]);
    let (a, b) = (c(s.helix_segments[0]), c(s.helix_segments[1]));
    [a, b, 0.5 * (a + b)]
}

/// Polar mass moment of inertia of the gear body: the elements from the left helix to the right
/// helix inclusive [kg·m²].
fn body_polar_inertia(mesh: &ShaftMesh, cfg: &ShaftConfig) -> f64 {
    let lo = mesh.segment_bounds[cfg.helix_segments[0] - 1];
    let hi = mesh.segment_bounds[cfg.helix_segments[1]];
    let mut z = 0.0;
    let mut j = 0.0;
    for e in &mesh.elements {
        let mid = z + 0.5 * e.length;
        if mid > lo && mid < hi {
            j += e.polar_inertia();
        }
        z += e.length;
    }
    j
}

fn add_block(target: &mut Mat<f64>, first_dof: usize, m: &Mat12, scale: f64) {
    for i in 0..12 {
        for j in 0..12 {
            target[(first_dof + i, first_dof + j)] += scale * m[(i, j)];
        }
    }
}

/// Adds s·VᵀV on the mesh DOFs.
fn add_mesh(target: &mut Mat<f64>, m: &MeshCoupling, s: f64) {
    for (a, &da) in m.dofs.iter().enumerate() {
        for (b, &db) in m.dofs.iter().enumerate() {
            target[(da, db)] += s * m.v[a] * m.v[b];
        }
    }
}

fn add_bearing(target: &mut Mat<f64>, dofs: [usize; 2], m: &SMatrix<f64, 2, 2>) {
    for a in 0..2 {
        for b in 0..2 {
            target[(dofs[a], dofs[b])] += m[(a, b)];
        }
    }
}

impl Rotor {
    /// Builds the model from a configuration (validated again here).
    pub fn from_config(cfg: &ModelConfig) -> Result<Rotor, ModelError> {
        cfg.validate()?;
        let material = Material::from_config(&cfg.material);
        let max_len = units::mm(cfg.max_element_length_mm);

        let required = |name: ShaftName, sc: &ShaftConfig| {
            let mut r: Vec<f64> = match cfg.mesh.contact_nodes {
                ContactNodes::HelixCentres => helix_positions(sc).to_vec(),
                ContactNodes::Nearest => Vec::new(),
            };
            r.extend(
                cfg.bearings
                    .iter()
                    .filter(|b| b.shaft == name)
                    .map(|b| units::mm(b.z_mm)),
            );
            if cfg.monitored.shaft == name {
                r.push(units::mm(cfg.monitored.z_mm));
            }
            r
        };
        let pinion_shaft = ShaftMesh::new(
            &segments(&cfg.pinion),
            material,
            &required(ShaftName::Pinion, &cfg.pinion),
            max_len,
        );
        let gear_shaft = ShaftMesh::new(
            &segments(&cfg.gear),
            material,
            &required(ShaftName::Gear, &cfg.gear),
            max_len,
        );

        let np = pinion_shaft.node_z.len();
        let mut nodes: Vec<Node> = Vec::new();
        for (shaft, mesh) in [
            (ShaftName::Pinion, &pinion_shaft),
            (ShaftName::Gear, &gear_shaft),
        ] {
            nodes.extend(mesh.node_z.iter().enumerate().map(|(i, &z)| Node {
                shaft,
                z,
                index_on_shaft: i,
            }));
        }
        let ndof = 6 * nodes.len();
        let global = |shaft: ShaftName, z: f64| -> usize {
            match shaft {
                ShaftName::Pinion => pinion_shaft.node_at(z).expect("required node exists"),
                ShaftName::Gear => np + gear_shaft.node_at(z).expect("required node exists"),
            }
        };
        // The node a mesh attaches to on a shaft, for a contact point at `z`, and the node's z.
        let contact = |shaft: ShaftName, z: f64| -> (usize, f64) {
            let (mesh, first) = match shaft {
                ShaftName::Pinion => (&pinion_shaft, 0),
                ShaftName::Gear => (&gear_shaft, np),
            };
            let i = match cfg.mesh.contact_nodes {
                ContactNodes::HelixCentres => mesh.node_at(z).expect("helix node exists"),
                ContactNodes::Nearest => mesh.nearest_node(z),
            };
            (first + i, mesh.node_z[i])
        };

        // Shaft matrices.
        let spin_sign = match cfg.gear_pair.pinion_rotation {
            Rotation::Ccw => 1.0,
            Rotation::Cw => -1.0,
        };
        let pair = GearPair::from_config(&cfg.gear_pair, cfg.pinion.teeth, cfg.gear.teeth);
        let mut mass = Mat::zeros(ndof, ndof);
        let mut shaft_stiffness = Mat::zeros(ndof, ndof);
        let mut gyroscopic = Mat::zeros(ndof, ndof);
        for (first_node, mesh, spin) in [
            (0, &pinion_shaft, spin_sign),
            (np, &gear_shaft, -spin_sign * pair.ratio()),
        ] {
            for (e, el) in mesh.elements.iter().enumerate() {
                let d = 6 * (first_node + e);
                add_block(&mut mass, d, &el.mass(), 1.0);
                add_block(&mut shaft_stiffness, d, &el.stiffness(), 1.0);
                add_block(&mut gyroscopic, d, &el.gyroscopic(), spin);
            }
        }
        let shaft_damping = Mat::from_fn(ndof, ndof, |i, j| {
            cfg.shaft_damping_gamma_s * shaft_stiffness[(i, j)]
        });

        // Meshes.
        let arrangement = MeshArrangement {
            centre_line_angle: units::deg(cfg.gear_pair.centre_line_angle_deg),
            pinion_rotation: cfg.gear_pair.pinion_rotation,
        };
        let hp = helix_positions(&cfg.pinion);
        let hg = helix_positions(&cfg.gear);
        let gear_axial_offset = hp[2] - hg[2];
        let k_total = units::n_per_mm(cfg.mesh.stiffness_n_per_mm);
        let c_total = match cfg.mesh.damping {
            MeshDampingConfig::NsPerMm(c) => units::ns_per_mm(c),
            MeshDampingConfig::DampingRatio(zeta) => {
                let jp = body_polar_inertia(&pinion_shaft, &cfg.pinion);
                let jg = body_polar_inertia(&gear_shaft, &cfg.gear);
                2.0 * zeta * (k_total * equivalent_mass(jp, jg, &pair)).sqrt()
            }
        };
        let contacts: Vec<(usize, Hand, f64)> = match cfg.mesh.model {
            MeshModel::Herringbone => vec![(0, Hand::Plus, 0.5), (1, Hand::Minus, 0.5)],
            MeshModel::SingleHelical => vec![(2, Hand::Plus, 1.0)],
        };
        let meshes = contacts
            .into_iter()
            .map(|(which, hand, share)| {
                let (a, zp) = contact(ShaftName::Pinion, hp[which]);
                let (b, zg) = contact(ShaftName::Gear, hg[which]);
                // Contact plane in the pinion's axial coordinate; the arms from the nodes to it.
                let zc = 0.5 * (hp[which] + hg[which] + gear_axial_offset);
                let v =
                    arrangement.line_of_action(&pair, hand, zc - zp, zc - (zg + gear_axial_offset));
                let mut dofs = [0; 12];
                for i in 0..6 {
                    dofs[i] = 6 * a + i;
                    dofs[6 + i] = 6 * b + i;
                }
                MeshCoupling {
                    dofs,
                    v,
                    stiffness: share * k_total,
                    damping: share * c_total,
                }
            })
            .collect();

        let bearings = cfg
            .bearings
            .iter()
            .map(|b| {
                let node = global(b.shaft, units::mm(b.z_mm));
                BearingSupport {
                    name: b.name.clone(),
                    node,
                    dofs: [6 * node, 6 * node + 1],
                    coefficients: BearingCoefficients::from_config(&b.coefficients),
                }
            })
            .collect();

        let mz = units::mm(cfg.monitored.z_mm);
        let monitored = MonitoredPoint {
            label: cfg.monitored.label.clone(),
            node: global(cfg.monitored.shaft, mz),
            shaft: cfg.monitored.shaft,
            z: mz,
        };

        Ok(Rotor {
            ndof,
            nodes,
            mass,
            shaft_stiffness,
            shaft_damping,
            gyroscopic,
            meshes,
            bearings,
            monitored,
            pair,
            arrangement,
            pinion_shaft,
            gear_shaft,
            gear_axial_offset,
        })
    }

    /// Global DOF index of `local` at `node`.
    pub fn dof(&self, node: usize, local: Dof) -> usize {
        6 * node + local as usize
    }

    /// Spin of a shaft per unit pinion speed, signed about +z: ±1 for the pinion, ∓z_p/z_g for the
    /// gear [-].
    pub fn spin_ratio(&self, shaft: ShaftId) -> f64 {
        let s = match self.arrangement.pinion_rotation {
            Rotation::Ccw => 1.0,
            Rotation::Cw => -1.0,
        };
        match shaft {
            ShaftName::Pinion => s,
            ShaftName::Gear => -s * self.pair.ratio(),
        }
    }

    /// Speed-independent stiffness: shafts + meshes, no bearings [N/m, N·m/rad].
    pub fn structural_stiffness(&self) -> Mat<f64> {
        let mut k = self.shaft_stiffness.clone();
        for m in &self.meshes {
            add_mesh(&mut k, m, m.stiffness);
        }
        k
    }

    /// Speed-independent damping: shafts + meshes, no bearings, no gyroscopics [N·s/m].
    pub fn structural_damping(&self) -> Mat<f64> {
        let mut c = self.shaft_damping.clone();
        for m in &self.meshes {
            add_mesh(&mut c, m, m.damping);
        }
        c
    }

    /// Stiffness K_shaft + meshes + bearings at pinion speed `speed` [rad/s] → [N/m, N·m/rad].
    pub fn stiffness(&self, speed: f64) -> Mat<f64> {
        let mut k = self.structural_stiffness();
        for b in &self.bearings {
            add_bearing(&mut k, b.dofs, &b.coefficients.at(speed).0);
        }
        k
    }

    /// Damping C_shaft + meshes + bearings at pinion speed `speed` [rad/s], no gyroscopics [N·s/m].
    pub fn damping(&self, speed: f64) -> Mat<f64> {
        let mut c = self.structural_damping();
        for b in &self.bearings {
            add_bearing(&mut c, b.dofs, &b.coefficients.at(speed).1);
        }
        c
    }

    /// Total mass of both shafts Σ ρAL [kg].
    pub fn total_mass(&self) -> f64 {
        self.shaft_elements().map(|e| e.mass_total()).sum()
    }

    /// All shaft elements, pinion first.
    pub fn shaft_elements(&self) -> impl Iterator<Item = &ShaftElement> {
        self.pinion_shaft
            .elements
            .iter()
            .chain(&self.gear_shaft.elements)
    }
}
