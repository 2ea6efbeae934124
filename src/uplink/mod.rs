//! The uplink: a site's gearboxes seen at a central site over Zenoh (docs/design.md §Sites).
//! `keys` (pure, always built) says where each topic lands; `bridge` (feature `zenoh`) relays
//! the site's DDS topics there.

#[cfg(feature = "zenoh")]
pub mod bridge;
pub mod keys;
