//! One module a subcommand, each with its clap `Args` struct and its `exec`.

pub(crate) mod check;
pub(crate) mod diagnose;
pub(crate) mod equations;
pub(crate) mod example;
pub(crate) mod fe;
pub(crate) mod frequencies;
pub(crate) mod load_sharing;
pub(crate) mod modes;
pub(crate) mod report;
pub(crate) mod resonances;
pub(crate) mod response;
pub(crate) mod simulate;
pub(crate) mod stability;
pub(crate) mod stiffness;
pub(crate) mod sweep;
