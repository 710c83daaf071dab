//! The Python package `epicycle` end to end: builds the wheel with maturin (release, in
//! its own target folder), installs it into a fresh virtual environment and runs the
//! pytest suite `python/tests` against it, with `EPICYCLE_BIN` naming this crate's binary
//! so that the package's results are compared with the command line's.
//!
//! Needs `python3` with the pip packages `maturin`, `pytest`, `numpy`, `mypy`, `pyarrow` and
//! `dask[distributed]` (`.ci/run`
//! installs them). A missing one fails the test with the package to install; it never
//! skips.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn python() -> String {
    std::env::var("EPICYCLE_PYTHON").unwrap_or_else(|_| "python3".into())
}

fn run(cmd: &mut Command, what: &str) -> Output {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {what} ({cmd:?}): {e}"));
    if !out.status.success() {
        panic!(
            "{what} failed ({}):\n--- stdout\n{}\n--- stderr\n{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    out
}

/// Fails with the pip package to install when `module` cannot be imported.
fn require(py: &str, module: &str, package: &str) {
    let ok = Command::new(py)
        .args(["-c", &format!("import {module}")])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    assert!(
        ok,
        "the Python package test needs the pip package `{package}` for {py}: \
         pip install {package} (see .ci/run for the tested versions)"
    );
}

fn wheel_in(dir: &Path) -> PathBuf {
    let wheels: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("wheel folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "whl"))
        .collect();
    assert_eq!(
        wheels.len(),
        1,
        "expected one wheel in {}: {wheels:?}",
        dir.display()
    );
    wheels.into_iter().next().expect("one wheel")
}

#[test]
fn python_package_passes_pytest() {
    let py = python();
    let found = Command::new(&py).arg("--version").output();
    assert!(
        found.map(|o| o.status.success()).unwrap_or(false),
        "the Python package test needs {py} (Python 3.11 or later with pip)"
    );
    require(&py, "maturin", "maturin");
    require(&py, "pytest", "pytest");
    require(&py, "numpy", "numpy");
    require(&py, "mypy", "mypy");
    // The parameter studies' tests read the Parquet rows and run a Dask LocalCluster.
    require(&py, "pyarrow", "pyarrow");
    require(&py, "distributed", "dask[distributed]");

    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("workspace root");
    let work = Path::new(env!("CARGO_TARGET_TMPDIR")).join("python");
    let wheels = work.join("wheels");
    let venv = work.join("venv");
    for d in [&wheels, &venv] {
        if d.exists() {
            std::fs::remove_dir_all(d).expect("clean folder");
        }
    }
    std::fs::create_dir_all(&wheels).expect("wheel folder");

    // The wheel, built as a user would (docs/python.md): `maturin build --release`. Its own
    // target folder keeps the release build apart from the test build.
    run(
        Command::new(&py)
            .args(["-m", "maturin", "build", "--release", "--quiet", "-i"])
            .arg(&py)
            .arg("--out")
            .arg(&wheels)
            .current_dir(&root)
            .env("CARGO_TARGET_DIR", work.join("target")),
        "maturin build --release",
    );
    let wheel = wheel_in(&wheels);
    // One wheel for every CPython from 3.9 (the stable ABI, pyo3's `abi3-py39`).
    let wheel_name = wheel.file_name().and_then(|n| n.to_str()).unwrap_or("");
    assert!(
        wheel_name.contains("-abi3-"),
        "the wheel is not an abi3 wheel: {wheel_name}"
    );

    // A fresh virtual environment that sees the system's numpy, pytest and mypy; the
    // wheel is installed from the file only.
    run(
        Command::new(&py)
            .args(["-m", "venv", "--system-site-packages"])
            .arg(&venv),
        "python3 -m venv",
    );
    let vpy = venv.join("bin").join("python");
    run(
        Command::new(&vpy)
            .args(["-m", "pip", "install", "--quiet", "--no-index"])
            .arg(&wheel),
        "pip install the wheel",
    );

    let out = Command::new(&vpy)
        .args([
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "python/tests",
        ])
        .current_dir(&root)
        .env("EPICYCLE_BIN", env!("CARGO_BIN_EXE_epicycle"))
        .env("EPICYCLE_EXPECT_WHEEL", "1")
        .output()
        .expect("run pytest");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{text}");
    assert!(
        out.status.success(),
        "pytest failed ({}):\n{text}",
        out.status
    );
    assert!(text.contains(" passed"), "pytest ran no test:\n{text}");
}
