"""MATLAB files (format: mat): v5 through scipy, v7.3 (HDF5) through h5py, and real files.

The v7.3 files are written here with h5py the way MATLAB writes them (a 512-byte MATLAB header
in the HDF5 user block, datasets with a ``MATLAB_class`` attribute stored transposed, cells as
object references into ``#refs#``, a struct as a group); each is checked against the same data
written by ``scipy.io.savemat``, and against the arrays they were made from.

Real files: mvsivaselvan/CIE324-Swing-Project calibration/loadCellCalData.mat (SOURCES.md 3.2,
MIT) and maestrolab/SMA-REACT cal_sample_2 Fig2a_...2ndCycle.mat (SOURCES.md 1.6, BSD-3-Clause).
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest
import scipy.io
import yaml
from smacal_testing import external

from ingest.errors import DataFormatError, ManifestError
from ingest.readers.mat_file import mat_variables, read_mat
from ingest.session import load_session

HX711_MAT = external("mvsivaselvan_CIE324-Swing-Project/calibration/loadCellCalData.mat")
REACT_MAT = external("maestrolab_SMA-REACT/input/cal_sample_2/Fig2a_FAT01_429_E195HT_550C3hrAC_T_C_H_LB True 2ndCycle.mat")  # fmt: skip
N_ROWS = 50
LBF_N = 4.4482216152605  # N per pound-force, exact (NIST SP 811)
# Products and differences of whole counts and one factor in float64: a few ulps.
RTOL = 1e-12
# Values printed with 5 and 8 decimals: half their last digit.
PRINTED_5_DECIMALS = 5e-6
PRINTED_8_DECIMALS = 5e-9


def matlab_header() -> bytes:
    """The 128 bytes MATLAB puts before a v7.3 file's HDF5 data: text, subsystem offset,
    version 0x0200 and the endian mark 'IM' (MATLAB's MAT-file format, "Level 5 header")."""
    text = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Thu Dec 17 08:30:00 2026 HDF5 "
    text += b"schema 1.00 ."
    return text.ljust(116, b" ") + b" " * 8 + b"\x00\x02" + b"IM"


def _mark(node, matlab_class: str) -> None:
    node.attrs["MATLAB_class"] = np.bytes_(matlab_class)


def _matrix(parent, name: str, array: np.ndarray) -> h5py.Dataset:
    """A MATLAB double array: stored transposed (column-major), shape as MATLAB's reversed."""
    dataset = parent.create_dataset(name, data=np.atleast_2d(array).T)
    _mark(dataset, "double")
    return dataset


def write_v73(path, data: dict) -> None:
    """``data`` as MATLAB's ``save -v7.3`` writes it: arrays, dicts (structs), lists (cells)
    and str (char)."""
    with h5py.File(path, "w", userblock_size=512) as f:
        refs = f.create_group("#refs#")

        def put(parent, name, value):
            if isinstance(value, dict):
                group = parent.create_group(name)
                _mark(group, "struct")
                fields = np.empty(len(value), dtype=h5py.vlen_dtype(np.dtype("S1")))
                fields[:] = [np.frombuffer(k.encode(), dtype="S1") for k in value]
                group.attrs["MATLAB_fields"] = fields
                for key, item in value.items():
                    put(group, key, item)
            elif isinstance(value, list):  # a 1 x n cell, or r x c from a list of rows
                rows = value if isinstance(value[0], list) else [value]
                targets = np.empty((len(rows), len(rows[0])), dtype=h5py.ref_dtype)
                for i, row in enumerate(rows):
                    for j, item in enumerate(row):
                        put(refs, f"{name}_{i}_{j}", item)
                        targets[i, j] = refs[f"{name}_{i}_{j}"].ref
                _mark(parent.create_dataset(name, data=targets.T), "cell")
            elif isinstance(value, str):
                chars = parent.create_dataset(
                    name, data=np.frombuffer(value.encode("utf-16-le"), "<u2").reshape(-1, 1)
                )
                _mark(chars, "char")
                chars.attrs["MATLAB_int_decode"] = np.int32(2)
            else:
                _matrix(parent, name, np.asarray(value, dtype=np.float64))

        for name, value in data.items():
            put(f, name, value)
    with open(path, "r+b") as stream:
        stream.write(matlab_header())


def write_v5(path, data: dict) -> None:
    """The same data through scipy.io.savemat: lists become 1 x n cells, dicts structs."""

    def convert(value):
        if isinstance(value, dict):
            return {k: convert(v) for k, v in value.items()}
        if isinstance(value, list):
            rows = value if isinstance(value[0], list) else [value]
            cell = np.empty((len(rows), len(rows[0])), dtype=object)
            for i, row in enumerate(rows):
                for j, item in enumerate(row):
                    cell[i, j] = convert(item)
            return cell
        return value

    scipy.io.savemat(path, {k: convert(v) for k, v in data.items()})


@pytest.fixture
def data(rng) -> dict:
    """A logger's MATLAB workspace: an N x 3 matrix, a row vector, a nested struct, a cell, text."""
    matrix = np.column_stack(
        [np.arange(N_ROWS) * 0.1, rng.normal(size=N_ROWS), rng.normal(size=N_ROWS)]
    )
    return {
        "A": matrix,
        "t": np.arange(N_ROWS)[None, :] * 0.1,  # a 1 x N row vector
        "s": {"force": rng.normal(size=(N_ROWS, 1)), "inner": {"x": rng.normal(size=N_ROWS)}},
        "c": [rng.normal(size=(1, 7)), rng.normal(size=(N_ROWS, 1))],
        # a 2 x 2 cell: MATLAB counts cells down the columns, so q{2} is row 2, column 1
        "q": [[np.full(3, 11.0), np.full(3, 12.0)], [np.full(3, 21.0), np.full(3, 22.0)]],
        "note": "rig 3",
    }


@pytest.fixture(params=["v5", "v7.3"])
def mat_path(request, tmp_path, data):
    path = tmp_path / f"log_{request.param}.mat"
    (write_v5 if request.param == "v5" else write_v73)(path, data)
    return path


def test_the_v73_writer_makes_what_matlab_makes(tmp_path, data):
    path = tmp_path / "log.mat"
    write_v73(path, data)
    # scipy recognises MATLAB's v7.3 header and sends the reader to an HDF5 library
    with pytest.raises(NotImplementedError, match="7.3"):
        scipy.io.loadmat(path)
    with h5py.File(path, "r") as f:
        assert f["A"].shape == (3, N_ROWS)  # MATLAB's N x 3, stored column-major
        assert f["A"].attrs["MATLAB_class"] == b"double"


@pytest.mark.parametrize(
    "locator", ["A(:,1)", "A(:,3)", "t", "s.force", "s.inner.x", "c{2}", "q{2}", "q{3}"]
)
def test_v5_and_v73_give_the_arrays_they_were_written_from(tmp_path, data, locator):
    expected = {
        "A(:,1)": data["A"][:, 0], "A(:,3)": data["A"][:, 2], "t": data["t"][0],
        "s.force": data["s"]["force"][:, 0], "s.inner.x": data["s"]["inner"]["x"],
        "c{2}": data["c"][1][:, 0], "q{2}": np.full(3, 21.0), "q{3}": np.full(3, 12.0),
    }[locator]  # fmt: skip
    write_v5(tmp_path / "a.mat", data)
    write_v73(tmp_path / "b.mat", data)
    v5 = read_mat(tmp_path / "a.mat", [locator])
    v73 = read_mat(tmp_path / "b.mat", [locator])
    assert (v5.meta["mat_version"], v73.meta["mat_version"]) == ("5", "7.3")
    np.testing.assert_array_equal(v5.column(locator), expected)  # float64 both ways: exact
    np.testing.assert_array_equal(v73.column(locator), expected)


def test_a_missing_variable_lists_what_the_file_holds(mat_path):
    with pytest.raises(DataFormatError) as caught:
        read_mat(mat_path, ["B(:,2)"])
    message = str(caught.value)
    assert message.startswith(f"{mat_path}: field 'B(:,2)': no variable 'B'; the file holds: ")
    assert f"A (double {N_ROWS}x3)" in message and "c (cell 1x2)" in message
    assert any(name.startswith("s (struct") for name in mat_variables(mat_path))


@pytest.mark.parametrize(
    ("locator", "problem"),
    [
        ("A", f"'A' is a {N_ROWS}x3 matrix; give position: N (1 to 3) for its N-th column"),
        ("A(:,4)", f"'A' ({N_ROWS}x3) has 3 columns; position 4 is past them"),
        ("t(:,1)", f"'t' is a row vector (1x{N_ROWS}); remove position"),
        ("c{3}", "'c' is a cell 1x2; {3} is past its 2 cells"),
        ("s.torque", "struct 's' has no field 'torque'; its fields: force, inner"),
        ("A.x", f"'A' is a double {N_ROWS}x3, not a struct"),
        ("s{1}", "'s' is a struct"),
        ("note", "'note' is a char"),
        ("s.inner", "'s.inner' is a struct"),
        ("s.force!", "expected .field or {N} after 's.force' in the variable"),
    ],
)
def test_what_is_not_there_is_named(mat_path, locator, problem):
    with pytest.raises(DataFormatError) as caught:
        read_mat(mat_path, [locator])
    assert caught.value.field == locator
    assert problem in caught.value.problem


def test_series_of_one_sensor_must_have_one_length(mat_path):
    with pytest.raises(DataFormatError, match=r"has 7 values but 'A\(:,1\)' has 50"):
        read_mat(mat_path, ["A(:,1)", "c{1}"])


@pytest.mark.parametrize(
    "content",
    [b"", b"not a MAT-file at all\n" * 20, matlab_header() + bytes(400)],
    ids=["empty", "text", "v7.3 header without HDF5"],
)
def test_a_file_that_is_not_a_mat_file(tmp_path, content):
    path = tmp_path / "bad.mat"
    path.write_bytes(content)
    with pytest.raises(DataFormatError, match=f"^{path}: not a readable MAT-file"):
        read_mat(path, ["x"])


@pytest.mark.parametrize("kept", [0.3, 0.9])
def test_a_truncated_v73_file(tmp_path, data, kept):
    write_v73(tmp_path / "whole.mat", data)
    whole = (tmp_path / "whole.mat").read_bytes()
    path = tmp_path / "cut.mat"
    path.write_bytes(whole[: int(len(whole) * kept)])
    with pytest.raises(DataFormatError, match=f"^{path}: not a readable MAT-file"):
        read_mat(path, ["A(:,1)"])


def _session(folder, sensor: dict) -> None:
    manifest = {
        "session": "mat", "device": "sma_wire", "ambient_c": 23.0,
        "geometry": {"wire": {"diameter_m": 2.54e-4, "length_m": 0.1},
                     "load": {"kind": "blocked", "preload_n": 2.0}},
        "protocol": {"kind": "current", "unit": "A", "steps": [[0.0, 0.0]]},
        "sensors": {"rig": sensor},
    }  # fmt: skip
    (folder / "session.yaml").write_text(yaml.safe_dump(manifest), encoding="utf-8")


def test_a_v73_session_with_a_time_variable_and_matrix_columns(tmp_path, data):
    write_v73(tmp_path / "log.mat", data)
    _session(tmp_path, {
        "file": "log.mat", "format": "mat",
        "time": {"variable": "A", "position": 1, "unit": "s"},
        "channels": {"force": {"variable": "A", "position": 2, "unit": "N"},
                     "displacement": {"variable": "s.inner.x", "unit": "mm"}},
    })  # fmt: skip
    rec = load_session(tmp_path).recording
    np.testing.assert_array_equal(rec["force"].time, data["A"][:, 0])
    np.testing.assert_array_equal(rec["force"].values, data["A"][:, 1])
    np.testing.assert_allclose(rec["displacement"].values, data["s"]["inner"]["x"] * 1e-3)
    assert rec["force"].provenance.locator == "variable 'A(:,2)'"


@pytest.mark.parametrize(
    ("channel", "key", "problem"),
    [
        ({"column": "A", "unit": "N"}, "channels.force.variable", "format 'mat' locates data"),
        ({"variable": "A", "column": "A", "unit": "N"}, "channels.force.variable",
         "give column or variable"),
        ({"variable": "2A", "unit": "N"}, "channels.force.variable", "expected a MATLAB variable"),
        ({"variable": "A", "position": 0, "unit": "N"}, "channels.force.position",
         "expected a column number >= 1"),
    ],
)  # fmt: skip
def test_manifest_errors_of_a_mat_sensor(tmp_path, data, channel, key, problem):
    write_v5(tmp_path / "log.mat", data)
    _session(tmp_path, {"file": "log.mat", "format": "mat", "time": {"rate_hz": 10.0},
                        "channels": {"force": channel}})  # fmt: skip
    with pytest.raises(ManifestError) as caught:
        load_session(tmp_path)
    assert caught.value.key == f"sensors.rig.{key}"
    assert caught.value.problem.startswith(problem)


def test_variable_is_refused_outside_a_mat_sensor(tmp_path):
    (tmp_path / "log.csv").write_text("t,F\n0,1\n1,2\n", encoding="utf-8")
    _session(tmp_path, {"file": "log.csv", "format": "csv", "time": {"column": "t", "unit": "s"},
                        "channels": {"force": {"variable": "F", "unit": "N"}}})  # fmt: skip
    with pytest.raises(ManifestError) as caught:
        load_session(tmp_path)
    assert caught.value.key == "sensors.rig.channels.force.variable"
    assert "format mat" in caught.value.problem


def test_real_hx711_calibration_file_load_cells_in_columns_4_and_5():
    raw = read_mat(HX711_MAT, ["acquiredData(:,4)", "acquiredData(:,5)"])
    cell_a, cell_b = raw.column("acquiredData(:,4)"), raw.column("acquiredData(:,5)")
    # read from the file with scipy.io.whosmat/loadmat by hand: 2046 x 5 doubles; first row
    # 0 0 0 2419 11559, last row 0 0 0 2245 11238
    assert cell_a.size == cell_b.size == 2046
    assert (cell_a[0], cell_b[0], cell_a[-1], cell_b[-1]) == (2419.0, 11559.0, 2245.0, 11238.0)
    assert mat_variables(HX711_MAT) == ["acquiredData (double 2046x5)"]


def test_real_nitihf_curves_are_cells_of_row_vectors():
    raw = read_mat(REACT_MAT, ["Xdata_SampTemp_degC{1}", "Ydata_TrueStrain_pct{1}"])
    temperature = raw.column("Xdata_SampTemp_degC{1}")
    strain = raw.column("Ydata_TrueStrain_pct{1}")
    # by hand: 12 cells of 1 x n doubles, the first of 970 samples starting 30.65449 degC,
    # 3.58789308 % (printed with scipy.io.loadmat)
    assert temperature.size == strain.size == 970
    assert temperature[0] == pytest.approx(30.65449, abs=PRINTED_5_DECIMALS)
    assert strain[0] == pytest.approx(3.58789308, abs=PRINTED_8_DECIMALS)
    assert "Xdata_SampTemp_degC (cell 1x12)" in mat_variables(REACT_MAT)
    # the curves' plot colours are uint8 cells (red [1 0 0] first): integers read as numbers
    np.testing.assert_array_equal(read_mat(REACT_MAT, ["LineColors{1}"]).column("LineColors{1}"),
                                  [1.0, 0.0, 0.0])  # fmt: skip


def test_complex_values_are_not_a_series(tmp_path):
    scipy.io.savemat(tmp_path / "a.mat", {"z": np.array([[1 + 2j, 3 - 1j]])})
    with h5py.File(tmp_path / "b.mat", "w", userblock_size=512) as f:  # MATLAB: {real, imag}
        pairs = np.array([(1.0, 2.0), (3.0, -1.0)], dtype=[("real", "<f8"), ("imag", "<f8")])
        _mark(f.create_dataset("z", data=pairs.reshape(2, 1)), "double")
    with open(tmp_path / "b.mat", "r+b") as stream:
        stream.write(matlab_header())
    for name, found in (
        ("a.mat", "'z' is a complex128 1x2"),
        ("b.mat", "'z' is a complex double 1x2"),
    ):
        with pytest.raises(DataFormatError) as caught:
            read_mat(tmp_path / name, ["z"])
        assert caught.value.problem.startswith(f"{found}; expected numbers")


def test_a_rate_time_takes_no_position(tmp_path, data):
    write_v5(tmp_path / "log.mat", data)
    _session(tmp_path, {"file": "log.mat", "format": "mat", "time": {"rate_hz": 10.0, "position": 1},
                        "channels": {"force": {"variable": "t", "unit": "N"}}})  # fmt: skip
    with pytest.raises(ManifestError) as caught:
        load_session(tmp_path)
    assert caught.value.key.startswith("sensors.rig.time")  # (.position: a rate reads no column)


def test_real_hx711_mat_session_holds_the_40_lb_calibration(tmp_path):
    # The authors' scale, 1 lb per 1000 counts after the first sample (SOURCES.md 3.2), with the
    # counts calibrated straight to N; the file does not state its rate (the text log's ~10 Hz).
    _session(tmp_path, {
        "file": str(HX711_MAT), "format": "mat", "time": {"rate_hz": 10.0},
        "channels": {"force": {"variable": "acquiredData", "position": 4, "unit": "counts",
                               "scale": LBF_N / 1000.0, "tare": {"window": [0.0, 0.05]}}},
    })  # fmt: skip
    force = load_session(tmp_path).recording["force"]
    assert (force.unit, force.values.size) == ("N", 2046)
    # column 4 by hand: first 2419 counts, largest 43032 counts: 40.6 lb above the first sample,
    # the 40 lb top weight of the calibration
    assert force.values.max() == pytest.approx((43032 - 2419) / 1000.0 * LBF_N, rel=RTOL)
    assert force.provenance.locator == "variable 'acquiredData(:,4)'"
