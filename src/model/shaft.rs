//! A stepped shaft: segments → nodes → refined Timoshenko elements.
//!
//! Nodes sit at every segment boundary and at every required position (helix centres, bearings, the
//! monitored point); each interval between consecutive nodes is then split into equal elements no
//! longer than the maximum element length. Required positions therefore keep their physical place
//! under refinement.

use super::element::ShaftElement;
use super::material::Material;

/// Positions closer than this are the same node [m].
const SAME_NODE: f64 = 1e-9;

/// One uniform segment of a stepped shaft.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Outer diameter [m].
    pub diameter: f64,
    /// Length [m].
    pub length: f64,
}

/// A refined shaft: node positions and the element between each consecutive pair.
#[derive(Debug, Clone)]
pub struct ShaftMesh {
    /// Node positions from the shaft's left end, increasing [m].
    pub node_z: Vec<f64>,
    /// Elements; element `e` joins nodes `e` and `e + 1`.
    pub elements: Vec<ShaftElement>,
    /// Segment boundaries from the left end, `segments + 1` values [m].
    pub segment_bounds: Vec<f64>,
}

impl ShaftMesh {
    /// Meshes `segments`, with nodes at every `required` position (inside the shaft) and no element
    /// longer than `max_element_length` [m].
    pub fn new(
        segments: &[Segment],
        material: Material,
        required: &[f64],
        max_element_length: f64,
    ) -> Self {
        let mut bounds = vec![0.0];
        for s in segments {
            bounds.push(bounds.last().unwrap() + s.length);
        }
        let mut key: Vec<f64> = bounds.iter().chain(required).copied().collect();
        key.sort_by(f64::total_cmp);
        key.dedup_by(|a, b| (*a - *b).abs() < SAME_NODE);

        let mut node_z = vec![key[0]];
        let mut elements = Vec::new();
        for w in key.windows(2) {
            let (a, b) = (w[0], w[1]);
            let mid = 0.5 * (a + b);
            // The segment containing this interval (nodes at all bounds ⇒ exactly one).
            let seg = bounds
                .windows(2)
                .position(|s| mid >= s[0] && mid <= s[1])
                .unwrap();
            let n = ((b - a) / max_element_length - 1e-9).ceil().max(1.0) as usize;
            let len = (b - a) / n as f64;
            for i in 1..=n {
                node_z.push(if i == n { b } else { a + len * i as f64 });
                elements.push(ShaftElement {
                    length: len,
                    diameter: segments[seg].diameter,
                    material,
                });
            }
        }
        Self {
            node_z,
            elements,
            segment_bounds: bounds,
        }
    }

    /// The node at position `z` (within 1 nm), if any.
    pub fn node_at(&self, z: f64) -> Option<usize> {
        self.node_z
            .iter()
            .position(|&n| (n - z).abs() < SAME_NODE * 10.0)
    }

    /// The node nearest position `z` (the left one of two equally near).
    pub fn nearest_node(&self, z: f64) -> usize {
        (0..self.node_z.len())
            .min_by(|&a, &b| {
                (self.node_z[a] - z)
                    .abs()
                    .total_cmp(&(self.node_z[b] - z).abs())
            })
            .unwrap_or(0)
    }

    /// Centre of segment `i` (0-based) [m].
    pub fn segment_centre(&self, i: usize) -> f64 {
        0.5 * (self.segment_bounds[i] + self.segment_bounds[i + 1])
    }

    /// Total length [m].
    pub fn length(&self) -> f64 {
        *self.segment_bounds.last().unwrap()
    }
}
