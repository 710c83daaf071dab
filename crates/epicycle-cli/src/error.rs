//! The errors of bad input (exit code 2) and the list that gathers them, so that a
//! command reports every problem of its options at once.

use anyhow::{bail, Result};

/// An error whose message is complete for the user (exit code 2: bad input).
#[derive(Debug)]
pub(crate) struct InputError(pub(crate) String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// The input errors of one command, collected so that all are reported at once.
#[derive(Default)]
pub(crate) struct Problems(Vec<String>);

impl Problems {
    /// The value, or `None` with its error kept.
    pub(crate) fn take<T>(&mut self, r: Result<T>) -> Option<T> {
        match r {
            Ok(v) => Some(v),
            Err(e) => {
                self.0.push(e.to_string());
                None
            }
        }
    }

    /// Keeps one problem.
    pub(crate) fn push(&mut self, p: impl Into<String>) {
        self.0.push(p.into());
    }

    /// Keeps a problem when there is one.
    pub(crate) fn push_some(&mut self, p: Option<String>) {
        self.0.extend(p);
    }

    /// Whether no problem was kept.
    pub(crate) fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// An input error listing every problem (`N errors in the WHAT:` over a list when there
    /// are several, or `header` asks for one), or nothing to report.
    pub(crate) fn finish(self, what: &str, header: bool) -> Result<()> {
        match self.0.len() {
            0 => Ok(()),
            1 if !header => bail!(InputError(self.0[0].clone())),
            n => bail!(InputError(format!(
                "{n} error{} in the {what}:\n  - {}",
                if n == 1 { "" } else { "s" },
                self.0.join("\n  - ")
            ))),
        }
    }
}
