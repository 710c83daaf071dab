#!/usr/bin/env bash
# Runs each cargo-fuzz target for SECONDS (default 60) on the nightly toolchain and keeps
# what it finds under fuzz/artifacts/<target>/ (crashes, slow units, leaks).
# Needs: rustup toolchain nightly, `cargo install cargo-fuzz`.
set -euo pipefail
cd "$(dirname "$0")"
seconds=${1:-60}
for target in load_str units; do
    mkdir -p "corpus/$target"
    echo "== $target for ${seconds}s"
    # -timeout: a single input over 10 s counts as a hang; -rss_limit_mb: memory blow-ups.
    cargo +nightly fuzz run "$target" "corpus/$target" -- \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536
done
