"""Bad input at the command line (issue 14, item 11): each case exits 2 with one line on stderr
that names the file given, before any work, and writes nothing.

Most cases call ``calib.cli.main`` in this process (fast); the FFmpeg case runs ``calib`` in a
subprocess, as a user would, so that nothing else can have set up FFmpeg's logging first.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import pytest
import yaml
from smacal_testing import EXAMPLES, REPO, run_calib

from calib.cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, main

BAD = REPO / "tests" / "data" / "bad"
MCAP_MAGIC = b"\x89MCAP0\r\n"  # the first bytes of every MCAP file (MCAP specification)


def run(capfd: pytest.CaptureFixture[str], *args: str | Path) -> tuple[int, str]:
    """Exit code and stderr of ``calib ARGS`` run in this process."""
    code = main([str(a) for a in args])
    return code, capfd.readouterr().err


def one_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1, err
    return lines[0]


@pytest.fixture
def session(tmp_path: Path) -> Path:
    """A copy of the small example session wire-bias-spring."""
    return Path(shutil.copytree(EXAMPLES / "wire-bias-spring", tmp_path / "session"))


def _refuses_new_files(folder: Path) -> bool:
    try:
        handle, name = tempfile.mkstemp(dir=folder)
    except OSError:
        return True
    os.close(handle)
    os.unlink(name)
    return False


@pytest.fixture
def unwritable_folder(tmp_path: Path) -> Path:
    """A folder that refuses new files: a read-only temp folder, or (as root, whom the mode
    does not stop) /sys, which refuses them to everyone."""
    folder = tmp_path / "read-only"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        if _refuses_new_files(folder):
            yield folder
        elif Path("/sys").is_dir() and _refuses_new_files(Path("/sys")):
            yield Path("/sys")
        else:
            pytest.skip("no folder here refuses new files (root without a read-only /sys)")
    finally:
        folder.chmod(0o755)


# --- --out: a folder where a file is written, a file where a folder is, a read-only folder


def test_ingest_out_an_existing_folder_is_refused(capfd, session: Path, tmp_path: Path) -> None:
    out = tmp_path / "existing"
    out.mkdir()
    code, err = run(capfd, "ingest", session, "--out", out)
    assert code == EXIT_BAD_INPUT
    assert one_line(err) == (
        f"calib ingest: error: {out}: is a folder; expected a file name (an existing file is "
        "replaced)"
    )
    assert os.listdir(out) == [] and sorted(os.listdir(tmp_path)) == ["existing", "session"]


def test_ingest_out_an_existing_file_is_replaced(capfd, session: Path, tmp_path: Path) -> None:
    out = tmp_path / "rec.mcap"
    out.write_bytes(b"an older recording")
    code, _ = run(capfd, "ingest", session, "--out", out)
    assert code == EXIT_OK
    assert out.read_bytes().startswith(MCAP_MAGIC)
    assert sorted(os.listdir(tmp_path)) == ["rec.mcap", "session"]  # no temporary left


def test_out_below_a_file_is_refused(capfd, session: Path, tmp_path: Path) -> None:
    blocker = tmp_path / "notes.txt"
    blocker.write_text("a file, not a folder")
    code, err = run(capfd, "ingest", session, "--out", blocker / "rec.mcap")
    assert code == EXIT_BAD_INPUT
    assert one_line(err).endswith(f"cannot be created: {blocker} is a file, not a folder")


@pytest.mark.parametrize("command", ["ingest", "track", "fit", "simulate"])
def test_out_in_a_folder_that_refuses_new_files_is_refused_before_the_work(
    capfd, command: str, unwritable_folder: Path, tmp_path: Path
) -> None:
    # the input does not exist: an error about it would mean the work started first
    missing = tmp_path / "no-such-input"
    out = unwritable_folder / ("fit-out" if command == "fit" else "out.file")
    args = ["sma_wire"] if command == "simulate" else [missing]
    code, err = run(capfd, command, *args, "--out", out)
    assert code == EXIT_BAD_INPUT
    assert f"error: {out}: cannot write in folder {unwritable_folder}: " in one_line(err)


def test_fit_out_an_existing_file_is_refused_before_the_fit(capfd, tmp_path: Path) -> None:
    out = tmp_path / "fit.json"
    out.write_text("{}")
    code, err = run(capfd, "fit", tmp_path / "no-such-session", "--out", out)
    assert code == EXIT_BAD_INPUT  # names --out, not the missing session: checked first
    assert one_line(err) == (
        f"calib fit: error: {out}: is a file; expected a folder (an existing folder is "
        "written into)"
    )
    assert out.read_text() == "{}"


def test_track_overlay_an_existing_folder_is_refused(capfd, tmp_path: Path) -> None:
    code, err = run(
        capfd, "track", tmp_path / "v.mp4", "--out", tmp_path / "a.csv", "--overlay", tmp_path
    )
    assert code == EXIT_BAD_INPUT and f"error: {tmp_path}: is a folder" in one_line(err)


# --- time and values the fit cannot use: refused at reading, naming file and line


@pytest.mark.parametrize(
    ("case", "where"),
    [
        ("time_jump", "log.csv: line 5: field 't_s': time jumps to 1e+12 s"),
        ("epoch_nanoseconds", "log.csv: line 2: field 't_s': time starts at 1.76593e+18 s"),
        ("inf_in_data", "log.csv: line 4: field 'x_mm': found inf"),
    ],
)
def test_inspect_and_fit_refuse_time_and_values_they_cannot_use(
    capfd, case: str, where: str, tmp_path: Path
) -> None:
    code, err = run(capfd, "inspect", BAD / case)
    assert code == EXIT_BAD_INPUT and where in one_line(err)
    code, err = run(capfd, "fit", BAD / case, "--no-clean", "--out", tmp_path / "out")
    assert code == EXIT_BAD_INPUT and where in one_line(err)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("suffix", [".tdms", ".mcap"])
def test_inspect_of_an_empty_file_exits_2(capfd, suffix: str, tmp_path: Path) -> None:
    path = tmp_path / f"empty{suffix}"
    path.write_bytes(b"")
    code, err = run(capfd, "inspect", path)
    assert code == EXIT_BAD_INPUT
    assert one_line(err).startswith(f"calib inspect: error: {path}: file is empty (0 bytes)")


def test_a_simulation_too_long_for_memory_is_refused_before_any_work(capfd, tmp_path: Path) -> None:
    out = tmp_path / "s.csv"
    code, err = run(capfd, "simulate", "sma_wire", "--t-end", "1e12", "--out", out)
    assert code == EXIT_BAD_INPUT  # was a MemoryError with its traceback
    assert one_line(err).startswith("calib simulate: error: --t-end 1e+12 s with --dt 0.01 s asks")
    assert not out.exists()


# --- messages name the file the user gave


def test_params_errors_name_the_parameter_file(capfd, tmp_path: Path) -> None:
    params = tmp_path / "start.yaml"
    params.write_text("Ass: 50.0\n")
    code, err = run(capfd, "simulate", "sma_wire", "--params", params, "--out", tmp_path / "s.csv")
    assert code == EXIT_BAD_INPUT
    assert one_line(err).startswith(f"calib simulate: error: {params}: unknown parameter 'Ass'")
    params.write_text("As: {value: 50.0, min: 60.0}\n")  # outside its own bounds
    code, err = run(capfd, "simulate", "sma_wire", "--params", params, "--out", tmp_path / "s.csv")
    assert code == EXIT_BAD_INPUT
    assert one_line(err).startswith(f"calib simulate: error: {params}: parameter 'As'")
    assert not (tmp_path / "s.csv").exists()


def test_unknown_device_names_the_manifest_and_its_key(capfd, session: Path, tmp_path) -> None:
    manifest = session / "session.yaml"
    manifest.write_text(manifest.read_text().replace("device: sma_wire", "device: sma_wir"))
    code, err = run(capfd, "fit", session, "--out", tmp_path / "out")
    assert code == EXIT_BAD_INPUT
    assert one_line(err).startswith(
        f"calib fit: error: {manifest.resolve()}: device: unknown model 'sma_wir'"
    )


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ('{"schema": 99}', "schema must be one of"),
        ("not json", "not valid JSON"),
    ],
)
def test_report_errors_name_the_file_given(capfd, text: str, problem: str, tmp_path) -> None:
    given = tmp_path / "run-7.json"
    given.write_text(text)
    code, err = run(capfd, "report", given, "--out", tmp_path / "r.html")
    assert code == EXIT_BAD_INPUT
    assert one_line(err).startswith(f"calib report: error: {given}: {problem}")
    assert not (tmp_path / "r.html").exists()


# --- file: outside the session folder


def _naming(session: Path, file: str) -> Path:
    manifest = session / "session.yaml"
    manifest.write_text(manifest.read_text().replace("file: logger.csv", f"file: {file}"))
    return manifest


def test_a_file_beside_the_session_folder_is_read(capfd, session: Path, tmp_path: Path) -> None:
    data = tmp_path / "data"
    data.mkdir()
    shutil.move(session / "logger.csv", data / "logger.csv")
    _naming(session, "../data/logger.csv")
    code, _ = run(capfd, "inspect", session)
    assert code == EXIT_OK


def test_a_file_outside_the_session_is_named_and_not_quoted(
    capfd, session: Path, tmp_path: Path
) -> None:
    secret = tmp_path / "elsewhere" / "accounts"
    secret.parent.mkdir()
    secret.write_text("admin:hunter2:0:0:/root\nguest:letmein:1:1:/home\n")
    _naming(session, "../elsewhere/accounts")
    code, err = run(capfd, "inspect", session)
    line = one_line(err)
    assert code == EXIT_BAD_INPUT
    assert line.startswith(f"calib inspect: error: {secret.resolve()}: line 1: field 't_s': ")
    assert "hunter2" not in line and "admin" not in line


def test_a_device_named_as_a_data_file_is_said_to_be_one(capfd, session: Path) -> None:
    manifest = _naming(session, "/dev/zero")
    code, err = run(capfd, "inspect", session)
    assert code == EXIT_BAD_INPUT
    assert one_line(err) == (
        f"calib inspect: error: {manifest.resolve()}: sensors.logger.file: not a regular file "
        "(a folder or device): /dev/zero; expected a data file"
    )


def test_batch_refuses_a_session_naming_a_file_outside_its_root(capfd, tmp_path: Path) -> None:
    root = tmp_path / "root"
    session = Path(shutil.copytree(EXAMPLES / "wire-bias-spring", root / "s1"))
    outside = tmp_path / "logger.csv"
    shutil.move(session / "logger.csv", outside)
    _naming(session, str(outside))
    out = tmp_path / "out"
    code, err = run(capfd, "batch", root, "--out", out, "--workers", "1")
    assert code == EXIT_FAILED
    index = (out / "index.html").read_text(encoding="utf-8")
    assert "lies outside the batch root" in index and not (out / "s1" / "fit.json").exists()


# --- video: our one line, not FFmpeg's


def test_an_unreadable_video_gives_one_line_and_nothing_from_ffmpeg(tmp_path: Path) -> None:
    done = run_calib("track", BAD / "unreadable_video" / "top.mp4", "--out", tmp_path / "a.csv")
    assert done.returncode == EXIT_BAD_INPUT and done.stdout == ""
    assert one_line(done.stderr).endswith(
        "top.mp4: expected a video OpenCV/FFmpeg can decode, found an unreadable file"
    )


# --- YAML 1.2 numbers: exponents without a dot are numbers in every YAML the project reads


def test_exponents_without_a_dot_are_numbers_in_geometry_and_parameter_files(
    capfd, session: Path, tmp_path: Path
) -> None:
    manifest = session / "session.yaml"
    text = manifest.read_text()
    text = text.replace("diameter_m: 0.000254", "diameter_m: 254e-6")
    text = text.replace("stiffness_n_per_m: 1000.0", "stiffness_n_per_m: 1e3")
    manifest.write_text(text)
    params = tmp_path / "p.yaml"
    params.write_text("h: 1e2\nCA: {value: 8e6, min: 1e6, max: 2E7}\n")
    dotted = tmp_path / "dotted.yaml"
    dotted.write_text(
        yaml.safe_dump({"h": 100.0, "CA": {"value": 8.0e6, "min": 1.0e6, "max": 2.0e7}})
    )
    reference = session.parent / "reference"
    shutil.copytree(EXAMPLES / "wire-bias-spring", reference)
    outputs: list[str] = []
    for folder, parameters, name in ((session, params, "e.csv"), (reference, dotted, "d.csv")):
        code, err = run(capfd, "simulate", "sma_wire", "--session", folder, "--params", parameters,
                        "--out", tmp_path / name)  # fmt: skip
        assert code == EXIT_OK, err
        outputs.append((tmp_path / name).read_text())
    assert outputs[0] == outputs[1]  # 254e-6 == 0.000254, 1e3 == 1000.0, 1e2 == 100.0, ...
