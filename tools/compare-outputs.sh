#!/usr/bin/env bash
# Byte-for-byte comparison of two adhesion-cli binaries on the commands' defaults and on
# the `just accept` grid (issue #13: the library refactor must not change any output).
# Usage: tools/compare-outputs.sh OLD_BIN NEW_BIN [OUT_DIR]   (a few minutes on 2 cores)
# Compared: `run` (stdout), `simulate` (CSV + sidecar), `estimate`, `classify`, `sweep` on
# its defaults (every column but run_time_s), `calibrate` on its defaults, and both
# `just accept` sweeps with their `summarize` reports. Timing lines on stderr differ.
set -euo pipefail
old=$1 new=$2 out=${3:-out/compare-outputs}
one() {
    local b=$1 o=$2
    mkdir -p "$o"
    "$b" run > "$o/run.txt" 2> /dev/null
    "$b" simulate --duration 40 --seed 3 --condition low -q --output "$o/sim.csv"
    "$b" classify --input "$o/sim.csv" --output "$o/classify.csv" 2> "$o/classify.err"
    "$b" estimate --input "$o/sim.csv" --output "$o/estimate.csv" -q
    "$b" sweep --quiet --output "$o/sweep.csv"
    "$b" calibrate -q --output "$o/calibrate.toml"
    for t in "" --track; do
        "$b" sweep --conditions dry,wet,low,very-low,patches --speeds 20,30,40,50 \
            --irregularity-scales 0.5,1,2 --seeds 1..2 --duration 120 --quiet $t \
            --output "$o/accept$t.csv"
        "$b" summarize --input "$o/accept$t.csv" --output "$o/accept$t.md"
    done
    for f in sweep accept accept--track; do # drop run_time_s, the last column
        n=$(head -1 "$o/$f.csv" | tr , '\n' | wc -l)
        cut -d, -f1-$((n - 1)) "$o/$f.csv" > "$o/$f-norun.csv"
    done
}
one "$old" "$out/old"
one "$new" "$out/new"
status=0
for f in run.txt sim.csv sim.csv.scenario.toml classify.csv classify.err estimate.csv \
    sweep-norun.csv calibrate.toml accept-norun.csv accept.md accept--track-norun.csv \
    accept--track.md; do
    if cmp -s "$out/old/$f" "$out/new/$f"; then echo "same      $f"; else echo "DIFFERENT $f"; status=1; fi
done
exit $status
