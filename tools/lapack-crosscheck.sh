#!/usr/bin/env bash
# LAPACK cross-check of the estimator's CARE solver (cargo feature `lapack`).
#
# Installs Debian's libopenblas-dev if it is missing (runs `apt-get update` only when the
# install fails without it), then runs `cargo test --workspace --features
# lapack-crosscheck/lapack --test crosscheck` (crate tools/lapack-crosscheck: the estimator's
# CARE solver against LAPACK's eigenvector method; the rest ran without the feature).
# `--workspace` keeps the feature resolution of `cargo test --workspace`, so the
# dependencies already built are reused (with `-p estimator` they were resolved anew and
# rebuilt: 187 s of a 788 s CI run), and the crate links the system OpenBLAS itself
# (openblas-src, through ndarray-linalg, compiled a download client with rustls/aws-lc:
# ~90 s).
# If the library cannot be installed, prints "LAPACK cross-check SKIPPED: <reason>" and
# exits 0. Test failures exit non-zero.
#
# Usage: tools/lapack-crosscheck.sh   (in the workspace's target directory, or
#        CARGO_TARGET_DIR)
set -euo pipefail

cd "$(dirname "$0")/.."

skip() {
    echo "LAPACK cross-check SKIPPED: $1"
    exit 0
}

have_openblas() {
    dpkg-query -W -f='${Status}' libopenblas-dev 2>/dev/null | grep -q "install ok installed"
}

if ! have_openblas; then
    command -v apt-get >/dev/null 2>&1 || skip "libopenblas-dev is missing and apt-get is not available"
    if [ "$(id -u)" -ne 0 ]; then
        skip "libopenblas-dev is missing and this user is not root (cannot apt-get install)"
    fi
    export DEBIAN_FRONTEND=noninteractive
    if ! apt-get install -y --no-install-recommends libopenblas-dev >/tmp/lapack-crosscheck-apt.log 2>&1; then
        echo "apt-get install failed without an update; running apt-get update first"
        if ! apt-get update >>/tmp/lapack-crosscheck-apt.log 2>&1; then
            skip "apt-get update failed (see /tmp/lapack-crosscheck-apt.log)"
        fi
        if ! apt-get install -y --no-install-recommends libopenblas-dev >>/tmp/lapack-crosscheck-apt.log 2>&1; then
            skip "apt-get install libopenblas-dev failed (see /tmp/lapack-crosscheck-apt.log)"
        fi
    fi
    have_openblas || skip "libopenblas-dev still not installed after apt-get"
fi

# The FFI code is compiled only with the feature: lint it here (the same features as
# .ci/run's clippy step plus this one, so only this crate is checked again).
cargo clippy -q --workspace --all-targets --features adhesion-py/python,lapack-crosscheck/lapack -- -D warnings
echo "Running LAPACK cross-check: cargo test --workspace --features lapack-crosscheck/lapack --test crosscheck"
exec cargo test --workspace --features lapack-crosscheck/lapack --test crosscheck
