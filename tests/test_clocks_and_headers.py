"""Real logs as they come (issue 10, item 3, first part): any clock offset, a header written as a
comment, ragged rows and gaps in the time column."""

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
from vdspec.data import load_run  # noqa: E402
from vdspec.data.readers import channel_names, read_table_lines  # noqa: E402
from vdspec.errors import DataError, Location  # noqa: E402
from vdspec.spec.model import ChannelMap  # noqa: E402

EPOCH = 1_767_225_600.0  # 2026-01-01 00:00:00 UTC in Unix seconds


def _channels(**extra):
    def cm(signal, column, unit="", scale=1.0):
        return ChannelMap(signal, column, unit, None, scale, 0.0, Location("spec.yaml"))
    return {"time": cm("time", "t", "s"), "steering_wheel_angle": cm("steering_wheel_angle", "SWA", "deg",
                                                                     np.pi / 180), **extra}


def _write(path: Path, t, swa, fmt="%.3f") -> Path:
    np.savetxt(path, np.column_stack([t, swa]), delimiter=",", header="t,SWA", comments="", fmt=fmt)
    return path


@pytest.mark.parametrize("origin", [0.0, 12.34, 86_400.0 * 3, EPOCH])
def test_every_run_is_re_zeroed_at_its_start(tmp_path, origin):
    k = np.arange(500)
    swa = np.sin(0.05 * k)
    run = load_run(_write(tmp_path / "r.csv", origin + 0.01 * k, swa, fmt="%.6f"), _channels(), 0.01)
    assert run.t[0] == 0.0 and run.clock_start == pytest.approx(origin, abs=1e-6)
    np.testing.assert_array_equal(run.t, 0.01 * np.arange(run.t.size))  # exactly the grid
    # the values are the file's: the printed clock's rounding (1e-6 s) moves them by far less
    # than the signal changes in a sample
    np.testing.assert_allclose(run.signals["steering_wheel_angle"], np.deg2rad(swa[: run.t.size]), atol=1e-6)


def test_an_epoch_clock_run_gives_the_same_verdicts_and_numbers(tmp_path):
    """The issue's case: Unix seconds passed check, then the analysis refused the grid."""
    plain = synthetic.make_project(tmp_path / "plain")
    epoch = synthetic.make_project(tmp_path / "epoch")
    for path in sorted((tmp_path / "epoch" / "runs").glob("*.csv")):
        frame = pd.read_csv(path)
        frame["t"] = frame["t"] + EPOCH
        frame.to_csv(path, index=False, float_format="%.5f")
    docs = []
    for spec in (plain, epoch):
        out = spec.parent / "r.json"
        assert main(["check", str(spec)]) == 0
        status = main(["run", str(spec), "--json", str(out), "--html", str(spec.parent / "r.html"),
                       "--executor", "serial", "--no-cache"])
        docs.append((status, json.loads(out.read_text())))
    (s0, a), (s1, b) = docs
    assert s0 == s1 == 0 and a["summary"] == b["summary"]
    for ca, cb in zip((c for m in a["maneuvers"] for c in m["checks"]),
                      (c for m in b["maneuvers"] for c in m["checks"]), strict=True):
        assert ca["verdict"] == cb["verdict"]
        for key in ("experiment", "simulation"):
            va, vb = (ca.get(key) or {}).get("value"), (cb.get(key) or {}).get("value")
            if va is not None:
                # the same samples; only the time stamps differ, by float64's resolution at the
                # epoch (one ulp, 2.4e-7 s = 2.4e-5 of a 0.01 s sample): an interpolated value moves
                # by at most that share of its change over a sample
                assert vb == pytest.approx(va, rel=np.spacing(EPOCH) / 0.01, abs=1e-12)


def test_a_header_written_as_a_comment_is_the_header(tmp_path):
    path = tmp_path / "r.csv"
    path.write_text("# exported by the logger\n# t,SWA,YawRate\n0.00,1.0,2.0\n0.01,1.5,2.5\n0.02,2.0,3.0\n")
    assert channel_names(path) == ["t", "SWA", "YawRate"]
    data, line_of = read_table_lines(path, ["t", "YawRate"])
    np.testing.assert_array_equal(data["YawRate"], [2.0, 2.5, 3.0])
    assert line_of(0) == 3
    # numpy.savetxt's default: '# ' before the header, whitespace-separated
    np.savetxt(path, np.column_stack([[0.0, 0.01], [1.0, 2.0]]), header="t SWA")
    assert channel_names(path) == ["t", "SWA"]
    # a comment that is no header is still a comment
    path.write_text("# recorded 2026-05-12\nt,SWA\n0,1\n0.01,2\n")
    assert channel_names(path) == ["t", "SWA"]
    path.write_text("# 1,2\n0,1\n0.01,2\n")  # numbers are not names
    assert channel_names(path) == ["0", "1"]


@pytest.mark.parametrize("rows, line, fields", [
    ("0,1\n0.01,2,9,9,9\n0.02,3\n", 3, 5),    # three extra fields: was accepted silently
    ("0,1\n0.01\n0.02,3\n", 3, 1),            # a field short
])
def test_a_ragged_row_is_an_error_with_its_line(tmp_path, rows, line, fields):
    path = tmp_path / "r.csv"
    path.write_text("t,SWA\n" + rows)
    with pytest.raises(DataError) as exc:
        read_table_lines(path, ["t", "SWA"])
    assert exc.value.location.line == line
    assert exc.value.message == f"line {line} has {fields} field{'s' if fields != 1 else ''}, but the header " \
                                "(line 1) names 2 columns"


def test_trailing_delimiters_padding_and_quotes_are_not_ragged(tmp_path):
    path = tmp_path / "r.csv"
    path.write_text("t,SWA,Slow\n0,1,5,\r\n0.01,2,,\r\n")  # a trailing ',' and an empty (padded) cell
    data, _ = read_table_lines(path, ["t", "SWA"])
    np.testing.assert_array_equal(data["SWA"], [1.0, 2.0])
    path.write_text('t,SWA,Note\n0,1,"a, b"\n0.01,2,c\n')  # a quoted delimiter is no separator
    np.testing.assert_array_equal(read_table_lines(path, ["SWA"])[0]["SWA"], [1.0, 2.0])


def test_jitter_and_a_dropped_sample_are_resampled(tmp_path):
    rng = np.random.default_rng(1)
    t = 0.01 * np.arange(300) + rng.uniform(-0.002, 0.002, 300)  # +-20 % jitter
    t = np.delete(t, 150)  # one dropped sample: a step of about 2 medians
    run = load_run(_write(tmp_path / "r.csv", t, np.ones(t.size), fmt="%.6f"), _channels(), 0.01)
    assert run.t.size > 290


def test_a_gap_is_an_error_naming_time_and_line(tmp_path):
    t = np.concatenate([0.01 * np.arange(100), 1.5 + 0.01 * np.arange(100)])  # 0.51 s missing
    path = _write(tmp_path / "r.csv", t, np.ones(t.size))
    with pytest.raises(DataError) as exc:
        load_run(path, _channels(), 0.01)
    msg = exc.value.message
    assert msg.startswith("time column 't' has a gap of 0.51 s at sample index 100, line 102 (t = 0.99 s after")
    assert "51 times its median step of 0.01 s" in msg and exc.value.location.line == 102
    assert "cut the run at the gap" in exc.value.hint


PREAMBLE = "Vehicle: compact car, test 12\nDriver: A. Tester\nDate;2026-05-12\n"


def test_header_line_skips_an_exports_preamble(tmp_path):
    from vdspec.spec.model import TextFormat

    path = tmp_path / "r.csv"
    path.write_text(PREAMBLE + "t;SWA;YawRate\n0,00;1,0;2,0\n% a note\n0,01;1,5;2,5\n0,02;x;3,0\n")
    layout = TextFormat(header_line=4, comment="%")
    assert channel_names(path, layout) == ["t", "SWA", "YawRate"]  # sniffed as ever: ';', decimal comma
    data, line_of = read_table_lines(path, ["t", "YawRate"], layout)
    np.testing.assert_array_equal(data["YawRate"], [2.0, 2.5, 3.0])
    assert [line_of(k) for k in range(3)] == [5, 7, 8]  # the file's own lines, the comment counted
    with pytest.raises(DataError) as exc:  # a bad cell is named at its own line
        read_table_lines(path, ["SWA"], layout)
    assert "non-numeric value 'x' at line 8" in exc.value.message
    with pytest.raises(DataError) as exc:
        channel_names(path, TextFormat(header_line=20))
    assert exc.value.message == "the file has 8 lines, so it has no header line 20 (csv.header_line)"
    path.write_text("\n" + "t,SWA\n0,1\n")
    with pytest.raises(DataError, match=r"the header line 1 \(csv.header_line\) is blank"):
        channel_names(path, TextFormat(header_line=1))


def test_another_comment_prefix(tmp_path):
    from vdspec.spec.model import TextFormat

    path = tmp_path / "r.csv"
    path.write_text("% t,SWA\n0,1\n  % skipped\n0.01,2\n")
    percent = TextFormat(comment="%")
    assert channel_names(path, percent) == ["t", "SWA"]  # a header written as a '%' comment
    np.testing.assert_array_equal(read_table_lines(path, ["SWA"], percent)[0]["SWA"], [1.0, 2.0])
    assert channel_names(path) == ["% t", "SWA"]  # with '#' comments the first line is the header


def test_a_spec_reads_exports_with_a_preamble(tmp_path):
    plain = synthetic.make_project(tmp_path / "plain")
    spec = synthetic.make_project(tmp_path / "export")
    for run in sorted((tmp_path / "export" / "runs").glob("*.csv")):
        run.write_text(PREAMBLE + run.read_text())
    assert main(["check", str(spec)]) == 2  # the preamble's first line taken as the header
    text = spec.read_text()
    spec.write_text(text.replace("    channels:", "    csv: {header_line: 4}\n    channels:", 1))
    assert main(["check", str(spec)]) == 0
    docs = []
    for s in (plain, spec):
        out = s.parent / "r.json"
        main(["run", str(s), "--json", str(out), "--html", str(s.parent / "r.html"), "--executor", "serial",
              "--no-cache"])
        docs.append(json.loads(out.read_text()))
    assert docs[0]["summary"] == docs[1]["summary"]
    assert [c["verdict"] for c in docs[0]["maneuvers"][0]["checks"]] == \
        [c["verdict"] for c in docs[1]["maneuvers"][0]["checks"]]


@pytest.mark.parametrize("csv, message", [
    ("{header_line: 0}", "maneuvers[0].csv.header_line: expected the number of the line that names the columns "
                         "(1 = the first line), got the number 0"),
    ("{header_line: four}", "got the text 'four'"),
    ("{comment: ''}", "maneuvers[0].csv.comment: expected the text that starts a comment line, without blanks"),
    ("{delimiter: ';'}", "maneuvers[0].csv.delimiter: unknown key 'delimiter'"),
    ("[4]", "maneuvers[0].csv: expected a mapping, got a list"),
])
def test_bad_csv_settings_are_located_errors(tmp_path, capsys, csv, message):
    spec = synthetic.make_project(tmp_path)
    spec.write_text(spec.read_text().replace("    channels:", f"    csv: {csv}\n    channels:", 1))
    assert main(["check", str(spec)]) == 2
    printed = capsys.readouterr()
    assert message in printed.out + printed.err
