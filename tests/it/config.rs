//! Configuration loading and validation.
