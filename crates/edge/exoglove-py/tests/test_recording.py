"""A recording made by ``exoglove run --device sim --record`` reads back
with the right row count and hello."""

from __future__ import annotations

import json

import numpy as np
import pytest

from exoglove import read_recording


def test_a_sim_recording_reads_back(sim_run, tmp_path):
    csv = tmp_path / "rec.csv"
    run = sim_run("--no-web", "--record", str(csv), "--duration", "2", "--seed", "3")
    assert run.wait(timeout_s=300) == 0, run.output()
    log = run.output()
    published = int(log.split("published ")[1].split(" samples")[0])

    rec = read_recording(csv)
    df, hello = rec
    assert len(df) == published > 0
    assert rec.skipped_partial_bytes == 0
    with open(csv) as f:
        header = f.readline().strip().split(",")
        rows = sum(1 for _ in f)
    assert list(df.columns) == header and len(df) == rows
    assert df["seq"].dtype == np.uint64 and df["index.pip.ok"].dtype == bool
    assert (np.diff(df["seq"].to_numpy().astype(np.int64)) == 1).all()
    # The values are the CSV's, bit for bit.
    first = open(csv).read().splitlines()[1].split(",")
    col = header.index("index.pip.theta_rad")
    assert df["index.pip.theta_rad"].iloc[0] == float(first[col])

    sidecar = json.loads(csv.with_name("rec.csv.hello.json").read_text())
    assert hello == sidecar
    assert hello["type"] == "hello" and hello["device_id"]
    names = {j["name"] for j in hello["joints"]}
    assert {c.rsplit(".", 1)[0] for c in header if c.endswith(".theta_rad")} == names


def test_a_cut_row_is_skipped_and_counted(tmp_path):
    csv = tmp_path / "cut.csv"
    csv.write_text("seq,device_time_us,capture_ns,publish_ns,index.pip.theta_rad,index.pip.alpha_rad,index.pip.ok,force0_n\n"
                   "1,1000,5,6,0.5,1.0,1,0.25\n2,2000,7,8,0.")
    df, hello = read_recording(csv)
    assert len(df) == 1 and hello is None
    assert read_recording(csv).skipped_partial_bytes == len("2,2000,7,8,0.")


def test_a_broken_recording_is_a_value_error(tmp_path):
    csv = tmp_path / "bad.csv"
    csv.write_text("seq,device_time_us,capture_ns,publish_ns,index.pip.theta_rad,index.pip.alpha_rad,index.pip.ok\n"
                   "1,1000,5,6,0.5,1.0,maybe\n")
    with pytest.raises(ValueError, match=r'recording line 2: column "index.pip.ok" = "maybe": expected 1 or 0'):
        read_recording(csv)
    with pytest.raises(ValueError, match="recording"):
        read_recording(tmp_path / "missing.csv")
