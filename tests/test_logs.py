"""MDF 4/3 (asammdf) and Parquet (pyarrow) measurement files (issue 10, item 2): each format
round-trips (the libraries write the files here), channels of several groups and rasters, and a
recorded unit that contradicts the mapping."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import synthetic  # noqa: E402

from vdspec.cli import main  # noqa: E402
from vdspec.data import channel_names, load_run  # noqa: E402
from vdspec.errors import DataError, Location  # noqa: E402
from vdspec.spec.model import ChannelMap  # noqa: E402

asammdf = pytest.importorskip("asammdf", reason="MDF support needs asammdf (pip install 'vdspec[logs]')")
pq = pytest.importorskip("pyarrow.parquet", reason="Parquet support needs pyarrow (pip install 'vdspec[logs]')")

EPOCH = 1_767_225_600.0
DEG, KMH = np.pi / 180, 1 / 3.6


def cm(signal, column, unit, scale=1.0):
    return ChannelMap(signal, column, unit, None, scale, 0.0, Location("spec.yaml"))


def _two_rasters(path: Path, version: str = "4.10") -> Path:
    """A logger's file: steering and speed at 100 Hz, yaw rate at 50 Hz half a step later, a
    speed channel in both groups, every group's master named 'time', an epoch clock."""
    t1 = EPOCH + 0.01 * np.arange(500)
    t2 = EPOCH + 0.005 + 0.02 * np.arange(250)
    mdf = asammdf.MDF(version=version)
    mdf.append([asammdf.Signal(30 * np.sin(t1 - EPOCH), t1, name="SWA", unit="deg"),
                asammdf.Signal(np.full(t1.size, 70.0), t1, name="vx", unit="km/h")], comment="fast")
    mdf.append([asammdf.Signal(10 * np.cos(t2 - EPOCH), t2, name="YawRate", unit="deg/s"),
                asammdf.Signal(np.full(t2.size, 71.0), t2, name="vx", unit="km/h")], comment="slow")
    mdf.save(path, overwrite=True)
    mdf.close()
    return path


def _mapping(speed="vx[0]", yaw_unit="deg/s", time_unit="s"):
    return {"time": cm("time", "time", time_unit, 1.0 if time_unit == "s" else 1e-3),
            "steering_wheel_angle": cm("steering_wheel_angle", "SWA", "deg", DEG),
            "yaw_rate": cm("yaw_rate", "YawRate", yaw_unit, DEG),
            "speed": cm("speed", speed, "km/h", KMH)}


@pytest.mark.parametrize("version", ["4.10", "3.30"])
def test_mdf_channels_of_several_groups_on_their_own_rasters(tmp_path, version):
    path = _two_rasters(tmp_path / ("log.mf4" if version.startswith("4") else "log.mdf"), version)
    assert channel_names(path) == ["time[0]", "time[1]", "SWA", "vx[0]", "vx[1]", "YawRate"]
    run = load_run(path, _mapping(), 0.01)
    # re-zeroed at the latest start (the 50 Hz group's, 5 ms after the 100 Hz group's)
    assert run.t[0] == 0.0 and run.clock_start == pytest.approx(EPOCH + 0.005, abs=1e-6)
    ft = run.t + 0.005  # the grid on the signals' clock (from EPOCH)
    # each signal interpolated from its own raster: linear interpolation's error bound h^2/8 max|y''|
    np.testing.assert_allclose(run.signals["steering_wheel_angle"], 30 * DEG * np.sin(ft),
                               atol=30 * DEG * 0.01**2 / 8 + 1e-9)
    np.testing.assert_allclose(run.signals["yaw_rate"], 10 * DEG * np.cos(ft), atol=10 * DEG * 0.02**2 / 8 + 1e-9)
    np.testing.assert_allclose(run.signals["speed"], 70 * KMH)
    assert load_run(path, _mapping(speed="vx[1]"), 0.01).signals["speed"] == pytest.approx(71 * KMH)


def test_mdf_ambiguous_missing_and_contradicting_channels_are_errors(tmp_path):
    path = _two_rasters(tmp_path / "log.mf4")
    with pytest.raises(DataError) as exc:
        load_run(path, _mapping(speed="vx"), 0.01)
    assert "channel 'vx' is in 2 groups (0, 1) of the file" in exc.value.message
    assert exc.value.hint == "name the one you mean: 'vx[0]' or 'vx[1]'"
    with pytest.raises(DataError) as exc:
        load_run(path, _mapping(speed="Vx[0]"), 0.01)
    assert "channel 'Vx[0]' not found" in exc.value.message and "did you mean 'vx[0]'" in exc.value.message
    with pytest.raises(DataError) as exc:  # the file records deg/s, the mapping says m/s^2
        load_run(path, {**_mapping(), "yaw_rate": cm("yaw_rate", "YawRate", "m/s^2")}, 0.01)
    assert exc.value.message.startswith("channel 'YawRate' (yaw_rate) is recorded in 'deg/s', but the mapping "
                                        "says 'm/s^2'")
    with pytest.raises(DataError) as exc:
        load_run(path, _mapping(time_unit="ms"), 0.01)
    assert "MDF time stamps are seconds" in exc.value.message


def test_a_file_that_is_no_mdf_is_named(tmp_path):
    path = tmp_path / "log.mf4"
    path.write_text("t,SWA\n0,1\n")
    with pytest.raises(DataError) as exc:
        channel_names(path)
    assert exc.value.message.startswith("cannot read the file as MDF")


def test_parquet_round_trip_and_errors(tmp_path):
    import pyarrow as pa

    t = 0.01 * np.arange(200)
    table = pa.table({"t": t, "SWA": np.rad2deg(0.1 * t), "note": ["x"] * t.size})
    path = tmp_path / "run.parquet"
    pq.write_table(table, path)
    assert channel_names(path) == ["t", "SWA", "note"]
    run = load_run(path, {"time": cm("time", "t", "s"), "steering_wheel_angle":
                          cm("steering_wheel_angle", "SWA", "deg", DEG)}, 0.01)
    np.testing.assert_allclose(run.signals["steering_wheel_angle"], 0.1 * run.t, atol=1e-12)
    with pytest.raises(DataError) as exc:
        load_run(path, {"time": cm("time", "t", "s"), "speed": cm("speed", "swa", "km/h", KMH)}, 0.01)
    assert "column 'swa' not found" in exc.value.message and "did you mean 'SWA'" in exc.value.message
    with pytest.raises(DataError) as exc:
        load_run(path, {"time": cm("time", "t", "s"), "speed": cm("speed", "note", "km/h", KMH)}, 0.01)
    assert "column 'note' holds" in exc.value.message and "not numbers" in exc.value.message


def _convert(folder: Path, fmt: str) -> None:
    """The synthetic project's CSV runs written as MDF4 (one group, epoch clock) or Parquet."""
    for csv in sorted((folder / "runs").glob("*.csv")):
        frame = pd.read_csv(csv)
        if fmt == "mf4":
            t = frame["t"].to_numpy() + EPOCH
            mdf = asammdf.MDF(version="4.10")
            mdf.append([asammdf.Signal(frame[c].to_numpy(), t, name=c, unit=u)
                        for c, u in (("SWA", "deg"), ("YawRate", "deg/s"), ("Ay", "m/s^2"), ("vx", "km/h"))])
            mdf.save(csv.with_suffix(".mf4"), overwrite=True)
            mdf.close()
        else:
            frame.to_parquet(csv.with_suffix(".parquet"), index=False)
        csv.unlink()
    spec = folder / "spec.yaml"
    text = spec.read_text().replace("runs: runs/run*.csv", f"runs: runs/run*.{fmt}")
    if fmt == "mf4":
        text = text.replace("time: {column: t, unit: s}", "time: {column: time, unit: s}")
    spec.write_text(text)


@pytest.mark.parametrize("fmt", ["mf4", "parquet"])
def test_the_same_runs_in_mdf_or_parquet_give_the_same_results(tmp_path, fmt):
    docs = []
    for name, convert in (("csv", None), (fmt, fmt)):
        spec = synthetic.make_project(tmp_path / name)
        if convert:
            _convert(tmp_path / name, convert)
        out = tmp_path / f"{name}.json"
        assert main(["check", str(spec)]) == 0
        main(["run", str(spec), "--json", str(out), "--html", str(tmp_path / f"{name}.html"),
              "--executor", "serial", "--no-cache"])
        docs.append(json.loads(out.read_text()))
    a, b = docs
    assert a["summary"] == b["summary"]
    checks_a = [c for m in a["maneuvers"] for c in m["checks"]]
    checks_b = [c for m in b["maneuvers"] for c in m["checks"]]
    for ca, cb in zip(checks_a, checks_b, strict=True):
        assert ca["verdict"] == cb["verdict"]
        for key in ("experiment", "simulation"):
            va, vb = (ca.get(key) or {}).get("value"), (cb.get(key) or {}).get("value")
            if va is not None:
                # the same samples; MDF's epoch time stamps are exact to float64's resolution
                # there (2.4e-5 of a 0.01 s sample), which bounds the interpolated values' change
                assert vb == pytest.approx(va, rel=np.spacing(EPOCH) / 0.01, abs=1e-12)


def test_a_recorded_unit_of_another_factor_is_kept_for_a_warning(tmp_path):
    """rad/s recorded, deg/s mapped: the same dimension, so the run is read as mapped, and the run
    keeps both units for check's warning (an MDF file says what it holds)."""
    path = _two_rasters(tmp_path / "log.mf4")
    assert load_run(path, _mapping(), 0.01).recorded_units == {}
    run = load_run(path, {**_mapping(), "yaw_rate": cm("yaw_rate", "YawRate", "rad/s")}, 0.01)
    assert run.recorded_units == {"yaw_rate": ("deg/s", "rad/s")}
    from vdspec.data.plausibility import plausibility_warnings

    (found, message, hint), = [w for w in plausibility_warnings([run]) if "records" in w[1]]
    assert found is run
    assert message == ("run log: the file records yaw_rate in 'deg/s', the mapping reads it as 'rad/s': every "
                       "value is taken 57.3 times larger than the file says")
    assert hint == "if the file is right, map yaw_rate with unit: deg/s"


def test_check_warns_about_a_recorded_unit_of_another_factor(tmp_path, capsys):
    spec = synthetic.make_project(tmp_path / "p")
    _convert(tmp_path / "p", "mf4")
    text = spec.read_text()
    assert "{column: YawRate, unit: deg/s}" in text
    spec.write_text(text.replace("{column: YawRate, unit: deg/s}", "{column: YawRate, unit: rad/s}"))
    assert main(["check", str(spec)]) == 0  # a warning, not an error
    printed = capsys.readouterr()
    assert (printed.out + printed.err).count("the file records yaw_rate in 'deg/s', the mapping reads it as "
                                             "'rad/s': every value is taken 57.3 times larger") == 5
