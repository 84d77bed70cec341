#!/usr/bin/env bash
# The Python package's CI step (.ci/run, after `cargo test --workspace`; .ci/run's clippy
# step lints the bindings with `--features adhesion-py/python`): build the wheel in a
# fresh venv with pip's own maturin, run the pytest suite (results against the CLI to
# 1e-12, bad input, streaming = batch) and the quickstart.
# The wheel is built with the dev profile (the workspace's: dependencies at opt-level 3)
# and the tests compare against the dev-profile CLI that `cargo test` already built, so
# the step reuses the test build's artefacts; floating-point results do not depend on the
# profile. Usage: bash tools/python-ci.sh   (needs python3 with venv and network to PyPI)
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
py=${PYTHON:-python3}
venv=$(mktemp -d -t adhesion-py-ci.XXXXXX)
trap 'rm -rf "$venv"' EXIT
"$py" -m venv "$venv"
"$venv/bin/pip" install -q --disable-pip-version-check maturin numpy pandas pytest
export PYO3_PYTHON="$venv/bin/python"
echo "-- maturin build --profile dev (crates/adhesion-py)"
"$venv/bin/maturin" build -q --profile dev -m crates/adhesion-py/Cargo.toml -o "$venv/dist"
"$venv/bin/pip" install -q --disable-pip-version-check "$venv"/dist/adhesion-*.whl
echo "-- pytest crates/adhesion-py/python/tests"
# The reference: the dev-profile CLI that `cargo test --workspace` built (the fixture
# builds it with cargo when it is missing).
target=$(cargo metadata -q --format-version 1 --no-deps | "$venv/bin/python" -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')
if [ -x "$target/debug/adhesion-cli" ]; then export ADHESION_CLI="$target/debug/adhesion-cli"; fi
ADHESION_CLI_PROFILE=dev "$venv/bin/python" -m pytest -q -p no:cacheprovider crates/adhesion-py/python/tests
echo "-- examples/python/quickstart.py"
(cd "$venv" && "$venv/bin/python" "$OLDPWD/examples/python/quickstart.py" > /dev/null)
echo "python step: $(( $(date +%s) - start )) s"
