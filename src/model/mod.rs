//! The rotordynamic model of the herringbone gear-shaft-bearing system (docs/design.md §Model).
//!
//! Concepts, one per file: [`material`], the Timoshenko shaft [`element`], the refined [`shaft`]
//! layout, gear [`gear`] geometry, the line-of-action [`mesh`] coupling, [`bearing`] coefficients, the
//! assembled [`assembly::Rotor`], [`modal`] analysis at one speed and the [`campbell`] diagram.

pub mod assembly;
pub mod bearing;
pub mod campbell;
pub mod element;
pub mod gear;
pub mod material;
pub mod mesh;
pub mod modal;
pub mod shaft;

pub use assembly::{Dof, ModelError, Node, Rotor, ShaftId};
