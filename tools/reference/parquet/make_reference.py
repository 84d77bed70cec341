"""Parquet reference files written by pyarrow and by pandas, for the Rust reader's tests
(crates/adhesion/src/io/parquet.rs, tests `pyarrow_file_values_are_read_exactly`, …) and
the command-line round trip (crates/adhesion-cli/tests/integration/parquet.rs).

Every value is computed with integer arithmetic and one multiplication by a decimal
constant, which Rust repeats bit for bit (no transcendental functions, whose last bit may
differ between libms). Row k = 0 … 299 (200 Hz, 30 m/s):

  time_s     = k * 0.005
  distance_m = k * 0.15
  speed_mps  = 30.0
  sensor j (the 14 sensor columns, in the toolkit's order, j = 0 … 13):
             = ((k * (7 + 2 j) + 13 j) % 61 - 30) * (0.01 for *_acc_lat_mps2, else 0.001)
  ws2_yaw_rate_radps is missing (null; NaN in pandas) where k % 50 == 7.

pyarrow_sensors.parquet (pyarrow.parquet.write_table, its defaults: Snappy, dictionary
encoding of every column, data page v1; row groups of 128 rows, so 3 row groups), with
the sensor columns and:
  condition   string   "dry" for k < 150, else "wet"
  temp_f32    float32  k * 0.25
  count_i32   int32    k - 100
  count_u32   uint32   4_000_000_000 + k   (above i32::MAX: stored as INT32, UINT_32)
  big_i64     int64    k - 2**40
  maybe       float64  null where k % 3 == 0, else k * 0.5
  stamp       timestamp[us]   (a type the toolkit refuses to read as numbers)
  flag        bool            (likewise)
pyarrow_v2_plain.parquet: the same table, uncompressed, data page v2, no dictionary,
  one row group.
pandas_sensors.parquet (pandas.DataFrame.to_parquet, pyarrow engine, its defaults) with
  the sensor columns and condition (a pandas str column), maybe_int (nullable Int64:
  pd.NA where k % 4 == 0, else k), when (datetime64, stored as a timestamp); the index, named "sample"
  (k + 1000), is stored as a column "sample".
zstd.parquet: time_s and speed_mps of the first 10 rows, Zstandard-compressed (a codec the
  toolkit's build does not read: the refusal is tested).

Run: python3 tools/reference/parquet/make_reference.py   (pip install pyarrow pandas)
Writes the files and VERSIONS.txt next to this script.
"""
import datetime
import pathlib
import sys

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

HERE = pathlib.Path(__file__).resolve().parent
N = 300

SENSORS = (
    [f"ws{i}_acc_lat_mps2" for i in range(1, 5)]
    + [f"ws{i}_yaw_rate_radps" for i in range(1, 5)]
    + ["bogie1_acc_lat_mps2", "bogie2_acc_lat_mps2"]
    + ["bogie1_yaw_rate_radps", "bogie2_yaw_rate_radps"]
    + ["body_acc_lat_mps2", "body_yaw_rate_radps"]
)


def sensor(k, j):
    scale = 0.01 if SENSORS[j].endswith("_acc_lat_mps2") else 0.001
    return float((k * (7 + 2 * j) + 13 * j) % 61 - 30) * scale


def gap(k):
    return k % 50 == 7


ks = range(N)
base = {
    "time_s": [k * 0.005 for k in ks],
    "distance_m": [k * 0.15 for k in ks],
    "speed_mps": [30.0 for _ in ks],
}
for j, name in enumerate(SENSORS):
    base[name] = [
        None if (name == "ws2_yaw_rate_radps" and gap(k)) else sensor(k, j) for k in ks
    ]

# pyarrow ---------------------------------------------------------------------------
cols = {name: pa.array(v, pa.float64()) for name, v in base.items()}
cols["condition"] = pa.array(["dry" if k < 150 else "wet" for k in ks], pa.string())
cols["temp_f32"] = pa.array([k * 0.25 for k in ks], pa.float32())
cols["count_i32"] = pa.array([k - 100 for k in ks], pa.int32())
cols["count_u32"] = pa.array([4_000_000_000 + k for k in ks], pa.uint32())
cols["big_i64"] = pa.array([k - 2**40 for k in ks], pa.int64())
cols["maybe"] = pa.array([None if k % 3 == 0 else k * 0.5 for k in ks], pa.float64())
t0 = datetime.datetime(2024, 5, 1, 12, 0, 0)
cols["stamp"] = pa.array(
    [t0 + datetime.timedelta(microseconds=5000 * k) for k in ks], pa.timestamp("us")
)
cols["flag"] = pa.array([k % 2 == 0 for k in ks], pa.bool_())
table = pa.table(cols)
pq.write_table(table, HERE / "pyarrow_sensors.parquet", row_group_size=128)
pq.write_table(
    table,
    HERE / "pyarrow_v2_plain.parquet",
    compression="none",
    use_dictionary=False,
    data_page_version="2.0",
)

# pandas ----------------------------------------------------------------------------
df = pd.DataFrame({name: np.array([np.nan if v is None else v for v in vals], dtype="float64")
                   for name, vals in base.items()})
df["condition"] = pd.Series(["dry" if k < 150 else "wet" for k in ks], dtype="str")
df["maybe_int"] = pd.array([pd.NA if k % 4 == 0 else k for k in ks], dtype="Int64")
df["when"] = pd.to_datetime([t0 + datetime.timedelta(microseconds=5000 * k) for k in ks])
df.index = pd.Index([k + 1000 for k in ks], name="sample")
df.to_parquet(HERE / "pandas_sensors.parquet")

# a codec the toolkit does not read ---------------------------------------------------
small = pa.table({"time_s": base["time_s"][:10], "speed_mps": base["speed_mps"][:10]})
pq.write_table(small, HERE / "zstd.parquet", compression="zstd")

(HERE / "VERSIONS.txt").write_text(
    f"python {'.'.join(map(str, sys.version_info[:3]))}\n"
    f"pyarrow {pa.__version__}\n"
    f"pandas {pd.__version__}\n"
    f"numpy {np.__version__}\n"
)
for p in sorted(HERE.glob("*.parquet")):
    print(p.name, p.stat().st_size, "bytes")
