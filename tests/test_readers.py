"""vdspec.data.readers: delimited text and MATLAB files, and every error a user can cause."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.io
from hypothesis import given, settings
from hypothesis import strategies as st

from vdspec.data import readers
from vdspec.data.readers import channel_names, read_table
from vdspec.errors import DataError, VdspecError


def write(path: Path, text: str, encoding: str = "utf-8") -> Path:
    path.write_bytes(text.encode(encoding))
    return path


def raises(fn, *args) -> DataError:
    with pytest.raises(DataError) as info:
        fn(*args)
    assert isinstance(info.value, VdspecError)
    return info.value


# --------------------------------------------------------------------------------------------
# delimited text
# --------------------------------------------------------------------------------------------


def test_csv_comma(tmp_path):
    p = write(tmp_path / "run01.csv", "t,SWA,YawRate\n0.00,1.5,-2\n0.01,2.5,1e-3\n0.02,3.5,4\n")
    assert channel_names(p) == ["t", "SWA", "YawRate"]
    data = read_table(p, ["YawRate", "t"])
    assert list(data) == ["YawRate", "t"]
    np.testing.assert_array_equal(data["t"], [0.0, 0.01, 0.02])
    np.testing.assert_array_equal(data["YawRate"], [-2.0, 1e-3, 4.0])
    assert data["t"].dtype == np.float64


def test_csv_semicolon_decimal_comma(tmp_path):
    p = write(tmp_path / "run.csv", "Zeit;Lenkwinkel;Gierrate\n0,00;1,5;-2,25\n0,01;2,5;3\n")
    assert channel_names(p) == ["Zeit", "Lenkwinkel", "Gierrate"]
    data = read_table(p, ["Zeit", "Lenkwinkel", "Gierrate"])
    np.testing.assert_array_equal(data["Zeit"], [0.0, 0.01])
    np.testing.assert_array_equal(data["Lenkwinkel"], [1.5, 2.5])
    np.testing.assert_array_equal(data["Gierrate"], [-2.25, 3.0])


def test_csv_semicolon_decimal_point(tmp_path):
    p = write(tmp_path / "run.csv", "t;y\n0.5;1.25\n1.5;2\n")
    np.testing.assert_array_equal(read_table(p, ["y"])["y"], [1.25, 2.0])


@pytest.mark.parametrize("suffix", [".tsv", ".txt", ".csv"])
def test_tab_separated(tmp_path, suffix):
    p = write(tmp_path / f"run{suffix}", "t\tlat acc\tr\n0\t0.5\t1\n0.01\t0.75\t2\n")
    assert channel_names(p) == ["t", "lat acc", "r"]
    np.testing.assert_array_equal(read_table(p, ["lat acc"])["lat acc"], [0.5, 0.75])


def test_tab_decimal_comma(tmp_path):
    p = write(tmp_path / "run.txt", "t\ty\n0,5\t1,25\n1,5\t2\n")
    np.testing.assert_array_equal(read_table(p, ["t", "y"])["y"], [1.25, 2.0])


def test_whitespace_separated_txt(tmp_path):
    p = write(tmp_path / "run.txt", "Time  Car.v   Car.YawRate\n0.0  10.0  0.1\n 0.01 11.0 0.2\n")
    assert channel_names(p) == ["Time", "Car.v", "Car.YawRate"]
    np.testing.assert_array_equal(read_table(p, ["Car.v"])["Car.v"], [10.0, 11.0])


def test_comments_blank_lines_quotes_and_spaces(tmp_path):
    text = (
        "# vehicle: compact car\n"
        "# date: 2012-05-04\n"
        "\n"
        '"t", "SWA", "Ay"\n'
        "0, 1, 2\n"
        "# driver lifted here\n"
        "1, 3, 4\n"
        "\n"
        "2, 5, 6\n"
    )
    p = write(tmp_path / "run.csv", text)
    assert channel_names(p) == ["t", "SWA", "Ay"]
    data = read_table(p, ["t", "SWA", "Ay"])
    np.testing.assert_array_equal(data["t"], [0, 1, 2])
    np.testing.assert_array_equal(data["Ay"], [2, 4, 6])


def test_decimal_comma_after_many_integer_lines(tmp_path):
    """The sniffer sees only the head; a decimal comma appearing later is still read."""
    rows = "".join(f"{i};0\n" for i in range(500)) + "500;1,5\n"
    p = write(tmp_path / "run.csv", "t;y\n" + rows)
    y = read_table(p, ["y"])["y"]
    assert y[-1] == 1.5 and y[0] == 0.0


def test_crlf_and_indented_comment_line_numbers(tmp_path):
    text = "t,y\r\n0,1\r\n   \r\n  # indented comment\r\n1,2\r\n2,bad\r\n"
    p = write(tmp_path / "run.csv", text)
    assert channel_names(p) == ["t", "y"]
    np.testing.assert_array_equal(read_table(p, ["t"])["t"], [0, 1, 2])
    err = raises(read_table, p, ["y"])
    assert "'bad' at line 6" in str(err)


def test_empty_cells_and_na_tokens_are_nan(tmp_path):
    p = write(tmp_path / "run.csv", "t,y\n0,1\n1,\n2,NaN\n3,4\n")
    y = read_table(p, ["y"])["y"]
    assert np.isnan(y[1]) and np.isnan(y[2]) and y[3] == 4.0


def test_bom_and_windows_encodings(tmp_path):
    p = write(tmp_path / "bom.csv", "\ufefft,y\n0,1\n")
    assert channel_names(p) == ["t", "y"]
    p = write(tmp_path / "cp1252.csv", "t;Lenkwinkel °\n0;1,5\n", encoding="cp1252")
    assert channel_names(p) == ["t", "Lenkwinkel °"]
    np.testing.assert_array_equal(read_table(p, ["Lenkwinkel °"])["Lenkwinkel °"], [1.5])


def test_header_only_gives_empty_columns(tmp_path):
    p = write(tmp_path / "run.csv", "t,y\n")
    data = read_table(p, ["t", "y"])
    assert data["t"].shape == (0,) and data["y"].shape == (0,)


def test_channel_names_reads_only_the_head(tmp_path):
    rows = "\n".join(f"{i * 0.01:.2f},{i}" for i in range(100_000))
    p = write(tmp_path / "big.csv", "t,y\n" + rows + "\n")
    assert channel_names(p) == ["t", "y"]


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.floats(allow_nan=False, allow_infinity=False, width=64), min_size=1, max_size=30
    ),
    st.sampled_from(["comma", "semicolon-decimal-comma", "tab"]),
)
def test_round_trip_exact(tmp_path_factory, values, style):
    """What a logger writes with full precision is read back bit for bit."""
    sep, conv = {
        "comma": (",", repr),
        "semicolon-decimal-comma": (";", lambda v: repr(v).replace(".", ",")),
        "tab": ("\t", repr),
    }[style]
    lines = [sep.join(["t", "y"])]
    lines += [sep.join([conv(float(i)), conv(v)]) for i, v in enumerate(values)]
    p = write(tmp_path_factory.mktemp("rt") / "run.csv", "\n".join(lines) + "\n")
    y = read_table(p, ["y"])["y"]
    np.testing.assert_array_equal(y, np.array(values, dtype=float))


@settings(max_examples=40, deadline=None)
@given(st.lists(st.from_regex(r"-?[0-9]{1,12}\.[0-9]{6,25}", fullmatch=True), min_size=2, max_size=20),
       st.booleans())
def test_long_decimals_are_correctly_rounded_on_both_parsers(tmp_path_factory, cells, with_gap):
    """More digits than a float64 holds: every cell reads as Python's (correctly rounded) float(),
    on the numpy path and on pandas' (a file with an empty cell), so that which parser read a file
    never moves a number."""
    lines = ["t,y"] + [f"{i},{c}" for i, c in enumerate(cells)]
    if with_gap:
        lines.append(f"{len(cells)},")  # an empty cell: pandas reads the file
    p = write(tmp_path_factory.mktemp("dig") / "run.csv", "\n".join(lines) + "\n")
    y = read_table(p, ["y"])["y"]
    np.testing.assert_array_equal(y[:len(cells)], np.array([float(c) for c in cells]))
    assert np.isnan(y[len(cells):]).all()


def test_plain_numbers_need_no_pandas(tmp_path):
    """A file of plain numbers is read without importing pandas (issue 9: import cost)."""
    import subprocess

    p = write(tmp_path / "run.csv", "t;y\n0;1,5\n0,01;2,25\n")
    code = ("import sys; from vdspec.data.readers import read_table; "
            f"print(read_table({str(p)!r}, ['y'])['y'].tolist(), 'pandas' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["[1.5,", "2.25]", "False"]


# --------------------------------------------------------------------------------------------
# text errors
# --------------------------------------------------------------------------------------------


def test_missing_file(tmp_path):
    p = tmp_path / "nope.csv"
    for fn in (lambda: channel_names(p), lambda: read_table(p, ["t"])):
        err = raises(fn)
        assert "measurement file not found" in str(err)
        assert str(p) in str(err)
        assert err.location.file == str(p)
        assert err.hint and "runs" in err.hint


def test_directory(tmp_path):
    d = tmp_path / "run.csv"
    d.mkdir()
    assert "directory" in str(raises(channel_names, d))


@pytest.mark.parametrize("name", ["run.xlsx", "run.h5", "run"])
def test_unsupported_extension(tmp_path, name):
    p = write(tmp_path / name, "whatever")
    err = raises(channel_names, p)
    text = str(err)
    assert str(p) in text
    assert "unsupported measurement file format" in text
    for suffix in (".csv", ".txt", ".tsv", ".mat", ".mf4", ".mdf", ".parquet"):
        assert suffix in text
    assert (p.suffix or "(no extension)") in text


def test_missing_column_suggests_close_match(tmp_path):
    p = write(tmp_path / "run01.csv", "t,SWA,YawRate,Ay\n0,1,2,3\n")
    err = raises(read_table, p, ["t", "YawRat"])
    text = str(err)
    assert str(p) in text
    assert "column 'YawRat' not found" in text
    assert "the file has: 't', 'SWA', 'YawRate', 'Ay'" in text
    assert "did you mean 'YawRate'?" in text
    assert isinstance(err, readers.MissingColumnError) and err.column == "YawRat"


def test_missing_column_suggests_case_insensitive_match(tmp_path):
    p = write(tmp_path / "run01.csv", "time,swa\n0,1\n")
    assert "did you mean 'swa'?" in str(raises(read_table, p, ["SWA"]))


def test_missing_column_without_close_match(tmp_path):
    p = write(tmp_path / "run01.csv", "t,SWA\n0,1\n")
    text = str(raises(read_table, p, ["lateral_acceleration"]))
    assert "not found" in text and "did you mean" not in text


def test_non_numeric_cell_names_line(tmp_path):
    text = "# header comment\nt,SWA,Ay\n0,1,2\n# a comment in the middle\n1,2,3\n2,x3,4\n3,oops,5\n"
    p = write(tmp_path / "run.csv", text)
    err = raises(read_table, p, ["t", "SWA"])
    msg = str(err)
    assert str(p) in msg
    assert "column 'SWA'" in msg
    assert "'x3'" in msg
    assert "at line 6" in msg  # physical line: comments and header counted
    assert "2 non-numeric values" in msg
    assert err.location.line == 6
    # other columns are fine
    np.testing.assert_array_equal(read_table(p, ["Ay"])["Ay"], [2, 3, 4, 5])


def test_non_numeric_decimal_comma_file(tmp_path):
    p = write(tmp_path / "run.csv", "t;y\n0,0;1,5\n0,1;n/a?\n")
    err = raises(read_table, p, ["y"])
    assert "column 'y'" in str(err) and "at line 3" in str(err)


def test_units_row_is_not_assumed(tmp_path):
    p = write(tmp_path / "run.csv", "t,SWA\ns,deg\n0,1\n")
    err = raises(read_table, p, ["t"])
    assert "column 't' has a non-numeric value 's' at line 2" in str(err)
    assert "units" in err.hint


def test_empty_file(tmp_path):
    p = write(tmp_path / "run.csv", "")
    assert "no header line" in str(raises(channel_names, p))
    p = write(tmp_path / "run2.csv", "# only a comment\n\n")
    assert "no header line" in str(raises(read_table, p, ["t"]))


def test_binary_data_in_text_file(tmp_path):
    p = tmp_path / "run.csv"
    p.write_bytes(b"\x00\x01\x02PK\x03\x04")
    assert "not delimited text" in str(raises(channel_names, p))


def test_duplicate_header_column(tmp_path):
    p = write(tmp_path / "run.csv", "t,y,y\n0,1,2\n")
    err = raises(read_table, p, ["y"])
    assert "column 'y' appears 2 times" in str(err)


# --------------------------------------------------------------------------------------------
# MATLAB v4 / v5
# --------------------------------------------------------------------------------------------


@pytest.fixture
def mat_v5(tmp_path):
    t = np.arange(5) * 0.01
    p = tmp_path / "run01.mat"
    scipy.io.savemat(
        p,
        {
            "t": t,                                   # saved as 1x5 row vector
            "swa_col": (t * 10).reshape(-1, 1),       # 5x1 column vector
            "n": np.arange(5, dtype=np.int16),        # integer class
            "matrix": np.ones((5, 3)),                # not a channel
            "label": "step steer 70 km/h",            # text: not a channel
            "meas": {"YawRate": t * 2, "Ay": t * 3, "sub": {"vx": t + 20}},
        },
        format="5",
    )
    return p, t


def test_mat_v5_names(mat_v5):
    p, _ = mat_v5
    names = channel_names(p)
    assert set(names) == {"t", "swa_col", "n", "meas.YawRate", "meas.Ay", "meas.sub.vx"}
    assert names.index("t") < names.index("swa_col")


def test_mat_v5_plain_and_struct(mat_v5):
    p, t = mat_v5
    data = read_table(p, ["t", "swa_col", "n", "meas.YawRate", "meas.sub.vx"])
    for v in data.values():
        assert v.dtype == np.float64 and v.ndim == 1
    np.testing.assert_array_equal(data["t"], t)
    np.testing.assert_array_equal(data["swa_col"], t * 10)
    np.testing.assert_array_equal(data["n"], np.arange(5))
    np.testing.assert_array_equal(data["meas.YawRate"], t * 2)
    np.testing.assert_array_equal(data["meas.sub.vx"], t + 20)


def test_mat_v4(tmp_path):
    p = tmp_path / "old.mat"
    scipy.io.savemat(p, {"t": np.arange(3.0), "y": np.arange(3.0) ** 2}, format="4")
    assert channel_names(p) == ["t", "y"]
    np.testing.assert_array_equal(read_table(p, ["y"])["y"], [0, 1, 4])


def test_mat_missing_variable_suggests(mat_v5):
    p, _ = mat_v5
    err = raises(read_table, p, ["meas.YawRat"])
    text = str(err)
    assert str(p) in text
    assert "variable 'meas.YawRat' not found" in text
    assert "did you mean 'meas.YawRate'?" in text
    err = raises(read_table, p, ["YawRate"])
    assert "did you mean 'meas.YawRate'?" in str(err)  # same name inside a struct


def test_mat_matrix_and_text_are_not_channels(mat_v5):
    p, _ = mat_v5
    err = raises(read_table, p, ["matrix"])
    assert "variable 'matrix' is a 5x3 matrix, not a vector" in str(err)
    err = raises(read_table, p, ["label"])
    assert "variable 'label' is text" in str(err)


def test_mat_corrupt(tmp_path):
    p = tmp_path / "broken.mat"
    p.write_bytes(b"this is not a mat file at all" * 10)
    err = raises(channel_names, p)
    assert "cannot read the MATLAB file" in str(err) and str(p) in str(err)
    assert "cannot read the MATLAB file" in str(raises(read_table, p, ["t"]))


# --------------------------------------------------------------------------------------------
# MATLAB v7.3 (HDF5)
# --------------------------------------------------------------------------------------------


def fake_v73(path: Path) -> Path:
    """The first 512 bytes of a MATLAB v7.3 file (the HDF5 user block) + the HDF5 signature."""
    text = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 ."
    head = text.ljust(116, b" ") + b"\x00" * 8 + b"\x00\x02" + b"IM"
    path.write_bytes(head.ljust(512, b"\x00") + b"\x89HDF\r\n\x1a\n" + b"\x00" * 64)
    return path


def test_scipy_reports_v73_as_not_implemented(tmp_path):
    """What scipy itself says about such a file (the message we replace)."""
    p = fake_v73(tmp_path / "run.mat")
    with pytest.raises(NotImplementedError, match="v7.3"):
        scipy.io.loadmat(p)


def test_v73_without_h5py(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "h5py", None)  # import h5py -> ImportError
    p = fake_v73(tmp_path / "run.mat")
    for fn in (lambda: channel_names(p), lambda: read_table(p, ["t"])):
        err = raises(fn)
        assert str(p) in str(err)
        assert err.message == (
            "this is a MATLAB v7.3 (HDF5) file; install h5py (pip install h5py) "
            "or save it with -v7"
        )


def test_v73_scipy_fallback_maps_message(tmp_path, monkeypatch):
    """Should the header sniffing miss a v7.3 file, scipy's error is mapped the same way."""
    monkeypatch.setattr(readers, "_is_hdf5_mat", lambda path: False)
    p = fake_v73(tmp_path / "run.mat")
    assert "install h5py (pip install h5py) or save it with -v7" in str(raises(channel_names, p))
    assert "install h5py" in str(raises(read_table, p, ["t"]))


def test_v73_with_h5py(tmp_path):
    h5py = pytest.importorskip("h5py")
    p = tmp_path / "run73.mat"
    t = np.arange(4) * 0.01
    with h5py.File(p, "w", userblock_size=512) as fh:
        ds = fh.create_dataset("t", data=t.reshape(1, -1))  # MATLAB stores column-major
        ds.attrs["MATLAB_class"] = np.bytes_("double")
        g = fh.create_group("meas")
        g.attrs["MATLAB_class"] = np.bytes_("struct")
        ds = g.create_dataset("YawRate", data=(2 * t).reshape(-1, 1))
        ds.attrs["MATLAB_class"] = np.bytes_("double")
        ds = fh.create_dataset("label", data=np.frombuffer(b"abc", dtype=np.uint8).astype(np.uint16).reshape(-1, 1))
        ds.attrs["MATLAB_class"] = np.bytes_("char")
    head = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, HDF5 schema 1.00 ."
    with open(p, "r+b") as fh:
        fh.write(head.ljust(116, b" ") + b"\x00" * 8 + b"\x00\x02IM")
    assert channel_names(p) == ["meas.YawRate", "t"]
    data = read_table(p, ["t", "meas.YawRate"])
    np.testing.assert_array_equal(data["t"], t)
    np.testing.assert_array_equal(data["meas.YawRate"], 2 * t)
    assert "did you mean 'meas.YawRate'?" in str(raises(read_table, p, ["meas.yawrate"]))
    assert "variable 'label' is text" in str(raises(read_table, p, ["label"]))
