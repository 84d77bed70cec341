"""Reads Parquet files written by adhesion-cli with pyarrow and pandas and checks them
against the CSV of the same run: the same columns in the same order, every number equal
bit for bit, the condition names equal, the column types (double, string).

Run (pip install pyarrow pandas):
  adhesion-cli simulate --duration 20 -q -o /tmp/run.csv
  adhesion-cli simulate --duration 20 -q -o /tmp/run.parquet
  adhesion-cli classify -q -i /tmp/run.parquet -o /tmp/adh.parquet
  adhesion-cli classify -q -i /tmp/run.csv -o /tmp/adh.csv
  python3 tools/reference/parquet/check_rust_written.py /tmp/run.csv /tmp/run.parquet /tmp/adh.csv /tmp/adh.parquet
Prints one line per pair and exits non-zero on a difference.
"""
import sys

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

TEXT = {"condition", "truth_ws1"} | {f"ws{i}_adhesion_true" for i in range(1, 5)}


def check(csv_path, parquet_path):
    meta = pq.ParquetFile(parquet_path).metadata
    table = pq.read_table(parquet_path)
    for field in table.schema:
        want = pa.string() if field.name in TEXT else pa.float64()
        assert field.type == want, f"{field.name}: {field.type}, expected {want}"
    # The CSV is read as text and parsed by Python's float(), the shortest round trip.
    text = pd.read_csv(csv_path, dtype=str, keep_default_na=False)
    frame = pd.read_parquet(parquet_path)
    assert list(text.columns) == list(frame.columns), "columns differ"
    assert len(text) == len(frame), f"{len(text)} rows vs {len(frame)}"
    for c in text.columns:
        if c in TEXT:
            assert (text[c].to_numpy() == frame[c].to_numpy()).all(), c
        else:
            a = np.array([float(v) for v in text[c]], dtype=np.float64)
            b = frame[c].to_numpy(dtype=np.float64)
            same = (a.view(np.uint64) == b.view(np.uint64)) | (np.isnan(a) & np.isnan(b))
            assert same.all(), f"{c}: {np.count_nonzero(~same)} values differ"
    print(
        f"{parquet_path}: {len(frame)} rows, {len(frame.columns)} columns, "
        f"{meta.num_row_groups} row group(s), created by {meta.created_by!r}: "
        f"equal to {csv_path} bit for bit (pyarrow {pa.__version__}, pandas {pd.__version__})"
    )


args = sys.argv[1:]
if not args or len(args) % 2:
    sys.exit(__doc__)
for i in range(0, len(args), 2):
    check(args[i], args[i + 1])
