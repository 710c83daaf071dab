//! Running the `epicycle` binary in the end-to-end tests.

// Each test file uses part of this.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// The binary, ready for arguments.
pub fn command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_epicycle"))
}

/// Runs the binary with `args`; its output as it is.
pub fn output(args: &[&str]) -> Output {
    command().args(args).output().expect("the binary runs")
}

/// A folder for test `name` of the test file `group` under the temporary directory,
/// removed if an earlier run left it (the process id keeps parallel runs apart).
pub fn temp_dir(group: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("epicycle-{group}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// What a run of the binary left.
pub struct Run {
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

/// Runs the binary with `args`.
pub fn epicycle(args: &[&str]) -> Run {
    let Output {
        status,
        stdout,
        stderr,
    } = command()
        .args(args)
        // Without RUST_BACKTRACE a panic prints "note: run with `RUST_BACKTRACE=1`".
        .env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LIB_BACKTRACE")
        .output()
        .expect("the epicycle binary runs");
    Run {
        code: status.code(),
        stdout: String::from_utf8(stdout).expect("stdout is UTF-8"),
        stderr: String::from_utf8(stderr).expect("stderr is UTF-8"),
    }
}

/// Runs a command that must succeed; returns stdout and stderr.
#[track_caller]
pub fn ok_run(args: &[&str]) -> Run {
    let r = epicycle(args);
    assert_eq!(r.code, Some(0), "epicycle {args:?} failed:\n{}", r.stderr);
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    r
}

/// Runs a command that must succeed; returns its stdout.
#[track_caller]
pub fn ok(args: &[&str]) -> String {
    ok_run(args).stdout
}

/// Runs a command that must fail cleanly (non-zero exit, an `error:` message, no panic
/// or backtrace); returns its stderr. With `error_first`, stderr must start with
/// `error:`; otherwise some line must (a command may print notes before it fails).
#[track_caller]
pub fn fails_cleanly(args: &[&str], error_first: bool) -> String {
    let r = epicycle(args);
    assert!(
        matches!(r.code, Some(c) if c != 0),
        "epicycle {args:?} should fail, exit {:?}:\n{}",
        r.code,
        r.stdout
    );
    if error_first {
        assert!(
            r.stderr.starts_with("error:"),
            "stderr of epicycle {args:?} does not start with 'error:':\n{}",
            r.stderr
        );
    } else {
        assert!(
            r.stderr.lines().any(|l| l.starts_with("error:")),
            "stderr of epicycle {args:?} has no line starting with 'error:':\n{}",
            r.stderr
        );
    }
    for bad in ["panicked", "RUST_BACKTRACE", "stack backtrace"] {
        assert!(
            !r.stderr.contains(bad),
            "epicycle {args:?} printed `{bad}`:\n{}",
            r.stderr
        );
    }
    r.stderr
}
