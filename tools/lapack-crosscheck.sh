#!/usr/bin/env bash
# LAPACK cross-check of the estimator's CARE solver (cargo feature `lapack`).
#
# Installs Debian's libopenblas-dev if it is missing (runs `apt-get update` only when the
# install fails without it), then runs `cargo test -p estimator --features lapack --test
# lapack_crosscheck` (the only test the feature gates; the rest ran without it).
# If the library cannot be installed, prints "LAPACK cross-check SKIPPED: <reason>" and
# exits 0. Test failures exit non-zero.
#
# Usage: tools/lapack-crosscheck.sh   (CARGO_TARGET_DIR is honoured; default
#        /work/target-estimator-lapack outside CI, cargo's default in CI)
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

if [ -z "${CARGO_TARGET_DIR:-}" ] && [ -z "${CI:-}" ]; then
    export CARGO_TARGET_DIR=/work/target-estimator-lapack
fi

echo "Running LAPACK cross-check: cargo test -p estimator --features lapack --test lapack_crosscheck"
exec cargo test -p estimator --features lapack --test lapack_crosscheck
