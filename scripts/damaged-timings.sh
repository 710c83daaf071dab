#!/usr/bin/env bash
# Regenerates the damaged-tooth timings quoted in docs/resonances-and-stability.md and
# docs/report.md: `epicycle resonances` and `epicycle report --quiet` (defaults) on the
# paper's gearbox and on Lin & Parker N = 3 and N = 5, with a damaged sun, planet or ring
# tooth (depth 0.3, one mesh period, the default 5 harmonics). Wall-clock seconds of the
# release binary, best of three; the load average is printed, since on a shared machine the
# times move with it.
#
#   scripts/damaged-timings.sh            # builds the release binary first
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p epicycle-cli
bin=target/release/epicycle
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

best_of_three() {
    local best=""
    for _ in 1 2 3; do
        local t0 t1 s
        t0=$(date +%s.%N)
        "$@" >/dev/null || { echo "failed: $*" >&2; exit 1; }
        t1=$(date +%s.%N)
        s=$(echo "$t1 - $t0" | bc -l)
        if [ -z "$best" ] || [ "$(echo "$s < $best" | bc -l)" = 1 ]; then best=$s; fi
    done
    printf "%.2f" "$best"
}

echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
printf "%-22s %-7s %14s %10s\n" gearbox tooth "resonances (s)" "report (s)"
for example in paper lin_parker_1999_n3 lin_parker_1999_n5; do
    for gear in sun planet ring; do
        file="$work/$example-$gear.toml"
        cp "examples/$example.toml" "$file"
        {
            echo
            echo "[mesh_variation.damage]"
            echo "gear = \"$gear\""
            [ "$gear" = planet ] && echo "planet = 1"
            echo "depth = 0.3"
        } >>"$file"
        r=$(best_of_three "$bin" resonances "$file") || exit 1
        p=$(best_of_three "$bin" report "$file" -o "$work/report-$example-$gear" --force --quiet) || exit 1
        printf "%-22s %-7s %14s %10s\n" "$example" "$gear" "$r" "$p"
    done
done
