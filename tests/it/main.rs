//! The one integration-test binary: each concept has its own module.
mod msgs_cdr;
#[cfg(feature = "ros")]
mod node;
