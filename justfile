# Recipes for the adhesion toolkit. Install just with `cargo install just`.
# `just ci` runs exactly what CI runs (.ci/run).

set shell := ["bash", "-euo", "pipefail", "-c"]

cli := "cargo run --release -q -p adhesion-cli --"
fig := "cargo run --release -q -p adhesion-figures --bin figures --"
out := "out/figures"

# List the recipes.
default:
    @just --list

# The README's test command.
test:
    cargo test --workspace

# Formatting and lints, as CI checks them.
lint:
    cargo fmt --all --check
    cargo clippy --workspace --all-targets -- -D warnings

# Everything CI runs.
ci:
    bash .ci/run

# Criterion benchmarks (release build; a few minutes).
bench:
    cargo bench --workspace -- --warm-up-time 1 --measurement-time 3

# Creep curves of the four conditions at 30 m/s (CSV in out/figures, SVG + PNG in docs/figures).
fig-creep:
    mkdir -p {{out}}
    {{cli}} creep-curve --speed 30 --creepage-max 0.02 --points 401 --output {{out}}/creep-curves.csv
    {{fig}} render docs/figures/specs/fig-creep.toml

# Paper Figure 1: lateral creep force on the leading wheelset, same track, four conditions.
fig1:
    mkdir -p {{out}}
    for c in dry wet low very-low; do \
        {{cli}} simulate --condition $c --speed 30 --duration 20 --seed 1 -q --output {{out}}/fig1-$c.csv; \
    done
    {{fig}} render docs/figures/specs/fig1.toml

# Every figure that exists so far.
figures: fig-creep fig1
