//! # epicycle-io
//!
//! The edges of epicycle: quantities with units ([`units`]), the gearbox file and its
//! two-stage validation ([`schema`]), the built-in examples ([`examples`]) and the
//! writers of results as text tables, JSON and CSV ([`output`]). Inside, everything is
//! SI (see `epicycle-core`); units appear only here.
//! Measured recordings (WAV, CSV, npy) are read by [`recording`].

#![warn(missing_docs)]

pub mod examples;
pub mod faults;
pub mod output;
pub mod pin_errors;
pub mod recording;
pub mod ring_modes;
pub mod schema;
pub mod units;

pub use schema::{load_file, load_str, load_str_in, load_table_in, read_file, LoadError, Loaded};
