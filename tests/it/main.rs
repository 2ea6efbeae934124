//! The one integration-test binary: each concept has its own module.

mod config;
mod model;
mod response;
