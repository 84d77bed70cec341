"""Fixtures: the adhesion-cli binary the results are compared with.

``ADHESION_CLI`` names it; otherwise it is built with cargo (``cargo build --release -p
adhesion-cli``, or the profile in ``ADHESION_CLI_PROFILE``, e.g. ``dev`` in CI, which
reuses the artefacts of ``cargo test``) and found in cargo's target directory. The
floating-point results do not depend on the optimisation level (Rust does not contract
or reorder floating-point operations), so a dev-profile CLI is as good a reference.
"""

import csv
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[4]


@pytest.fixture(scope="session")
def cli():
    exe = os.environ.get("ADHESION_CLI")
    if exe:
        return exe
    profile = os.environ.get("ADHESION_CLI_PROFILE", "release")
    subprocess.run(
        ["cargo", "build", "-q", "--profile", profile, "-p", "adhesion-cli"],
        cwd=ROOT,
        check=True,
    )
    meta = json.loads(
        subprocess.run(
            ["cargo", "metadata", "--format-version", "1", "--no-deps"],
            cwd=ROOT,
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    )
    folder = "debug" if profile == "dev" else profile
    return str(pathlib.Path(meta["target_directory"]) / folder / "adhesion-cli")


def read_csv(path):
    """A CSV as a dict of columns: float arrays, or object arrays of str."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    out = {}
    for k, name in enumerate(header):
        cells = [r[k] for r in body]
        try:
            out[name] = np.array([float(c) if c != "" else np.nan for c in cells])
        except ValueError:
            out[name] = np.array(cells, dtype=object)
    return out


@pytest.fixture(scope="session")
def run_cli(cli, tmp_path_factory):
    """Runs ``adhesion-cli ARGS... --output FILE`` and returns FILE read as columns."""

    def run(*args, output=True, quiet=True):
        d = tmp_path_factory.mktemp("cli")
        path = d / "out.csv"
        cmd = [cli, *args]
        if quiet and output:
            cmd.append("--quiet")
        if output:
            cmd += ["--output", str(path)]
        res = subprocess.run(cmd, check=True, capture_output=True, text=True)
        return read_csv(path) if output else res

    return run
