"""calib.service.uploads against hostile zips built here with zipfile: every refusal is one
UploadError line naming the archive and member, and a good session comes out byte for byte."""

from __future__ import annotations

import io
import stat
import struct
import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest

from calib.errors import CalibError
from calib.service.uploads import (
    RATIO_FREE_BYTES,
    UploadedFile,
    UploadError,
    UploadLimits,
    check_files,
    check_name,
    files_from_zip,
)

SESSION = b"session: rig-7\ndevice: sma_wire\n"
_CENTRAL = b"PK\x01\x02"  # the signature of a central directory entry (zip spec 4.3.12)
_CENTRAL_FIXED = struct.Struct("<4s6H3L5H2L")  # its 46 fixed bytes, before the name


def _info(name: str, mode: int | None = None) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=(2026, 12, 17, 9, 30, 0))
    if mode is not None:
        info.external_attr = mode << 16
    return info


def _zip(*members: tuple[str | zipfile.ZipInfo, bytes], deflate: bool = True) -> bytes:
    """A zip archive of MEMBERS (name or ZipInfo, data), as bytes."""
    buffer = io.BytesIO()
    method = zipfile.ZIP_DEFLATED if deflate else zipfile.ZIP_STORED
    with zipfile.ZipFile(buffer, "w", compression=method) as archive:
        for member, data in members:
            archive.writestr(member, data)
    return buffer.getvalue()


def _session_zip(**extra: bytes) -> bytes:
    return _zip(("session.yaml", SESSION), *extra.items())


def _refusal(
    data: bytes, limits: UploadLimits | None = None, archive: str = "rig.zip"
) -> UploadError:
    """The one-line UploadError files_from_zip raises on DATA, checked to name the archive."""
    with pytest.raises(UploadError) as caught:
        files_from_zip(io.BytesIO(data), limits or UploadLimits(), archive=archive)
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"{archive}: "), message
    return caught.value


def _patch_central(data: bytes, name: str, **fields: int) -> bytes:
    """DATA with fields of NAME's central directory entry replaced (flags, compressed,
    uncompressed), as a forger would: the local header is left as written."""
    positions = {"flags": 8, "compressed": 20, "uncompressed": 24}
    formats = {"flags": "<H", "compressed": "<L", "uncompressed": "<L"}
    patched = bytearray(data)
    start = data.index(_CENTRAL)
    while True:
        entry = _CENTRAL_FIXED.unpack_from(data, start)
        name_length, extra_length, comment_length = entry[10], entry[11], entry[12]
        entry_name = data[start + 46 : start + 46 + name_length].decode()
        if entry_name == name:
            for field, value in fields.items():
                struct.pack_into(formats[field], patched, start + positions[field], value)
            return bytes(patched)
        start += 46 + name_length + extra_length + comment_length


def _data_offset(data: bytes, name: str) -> int:
    """Where NAME's (compressed) data begin: after its local header, name and extra field."""
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        offset = archive.getinfo(name).header_offset
    name_length, extra_length = struct.unpack_from("<2H", data, offset + 26)
    return offset + 30 + name_length + extra_length


# --- names ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("session.yaml", "session.yaml"),
        ("video/cam.mp4", "video/cam.mp4"),
        ("./video//cam.mp4", "video/cam.mp4"),
        ("Ä/β.csv", "Ä/β.csv"),
        ("x" * 255, "x" * 255),
        ("é" * 127, "é" * 127),  # 254 UTF-8 bytes
    ],
)
def test_check_name_normalises_a_relative_path(name: str, expected: str) -> None:
    assert check_name(name) == expected


@pytest.mark.parametrize(
    ("name", "reason"),
    [
        ("/etc/x", "absolute"),
        ("C:\\x", "backslash"),
        ("C:/x", "absolute"),
        ("c:x", "absolute"),
        ("\\\\server\\x", "backslash"),
        ("a\\b.csv", "backslash"),
        ("../x", "'..'"),
        ("a/../../x", "'..'"),
        ("a/..", "'..'"),
        ("a\x00b", "control"),
        ("a\nb", "control"),
        ("a\x7fb", "control"),
        ("", "empty"),
        (".", "no file"),
        ("./", "no file"),
        ("x" * 256, "256 bytes"),
        ("d/" + "é" * 128, "256 bytes"),
        ("bad\udcff", "UTF-8"),  # a surrogate-escaped byte from a mis-decoded form field
    ],
)
def test_check_name_refuses_a_name_outside_the_session_folder(name: str, reason: str) -> None:
    with pytest.raises(UploadError) as caught:
        check_name(name)
    assert reason in str(caught.value) and "expected" in str(caught.value)
    assert "\n" not in str(caught.value)
    assert caught.value.file == name and caught.value.key is None


def test_upload_error_is_a_calib_error_with_file_and_key() -> None:
    error = UploadError("rig.zip: member 'x' is bad", file="x", key="archive")
    assert isinstance(error, CalibError) and isinstance(error, ValueError)
    assert (str(error), error.file, error.key) == ("rig.zip: member 'x' is bad", "x", "archive")
    assert UploadError("no file").file is None


@pytest.mark.parametrize(
    "limits",
    [
        {"max_files": 0},
        {"max_file_bytes": -1},
        {"max_total_bytes": -5},
        {"max_ratio": 0.5},
        {"max_ratio": float("nan")},
    ],
)
def test_limits_that_would_refuse_everything_are_refused(limits: dict[str, float]) -> None:
    ((field, value),) = limits.items()
    with pytest.raises(CalibError, match=f"UploadLimits.{field} = {value!r}; expected at least"):
        UploadLimits(**limits)


# --- a good archive ------------------------------------------------------------------------


def test_a_session_zip_yields_its_files_byte_for_byte(rng: np.random.Generator) -> None:
    raw = rng.bytes(5000)
    data = _zip(("session.yaml", SESSION), ("loadcell.csv", b"t,F\n0,1\n"), ("video/cam.mp4", raw))
    files = files_from_zip(io.BytesIO(data))
    assert files == [
        UploadedFile("session.yaml", SESSION),
        UploadedFile("loadcell.csv", b"t,F\n0,1\n"),
        UploadedFile("video/cam.mp4", raw),
    ]


def test_a_zip_is_read_from_a_path_as_from_a_stream(tmp_path: Path) -> None:
    path = tmp_path / "rig.zip"
    path.write_bytes(_session_zip(**{"log.csv": b"1,2\n"}))
    assert files_from_zip(path) == files_from_zip(io.BytesIO(path.read_bytes()))
    assert [file.name for file in files_from_zip(path)] == ["session.yaml", "log.csv"]


def test_a_finder_zip_yields_exactly_the_session_files() -> None:
    # what macOS Finder's "Compress" makes of a folder: the folder, its .DS_Store, and the
    # AppleDouble resource forks under __MACOSX/
    data = _zip(
        (_info("wire-blocked/", 0o40755), b""),
        (_info("wire-blocked/session.yaml", 0o100644), SESSION),
        (_info("wire-blocked/.DS_Store", 0o100644), b"\x00\x00\x00\x01Bud1"),
        (_info("wire-blocked/video/", 0o40755), b""),
        (_info("wire-blocked/video/cam.mp4", 0o100644), b"mp4 bytes"),
        (_info("wire-blocked/video/.DS_Store", 0o100644), b"Bud1"),
        (_info("__MACOSX/", 0o40755), b""),
        (_info("__MACOSX/wire-blocked/", 0o40755), b""),
        (_info("__MACOSX/wire-blocked/._session.yaml", 0o100644), b"\x00\x05\x16\x07"),
        (_info("__MACOSX/._wire-blocked", 0o100644), b"\x00\x05\x16\x07"),
    )
    assert files_from_zip(io.BytesIO(data)) == [
        UploadedFile("session.yaml", SESSION),
        UploadedFile("video/cam.mp4", b"mp4 bytes"),
    ]


def test_a_windows_zip_without_unix_modes_and_its_thumbs_db() -> None:
    session, thumbs = _info("rig/session.yaml"), _info("rig/Thumbs.db")
    for info in (session, thumbs):
        info.create_system, info.external_attr = 0, 0x20  # MS-DOS, the "archive" attribute
    files = files_from_zip(io.BytesIO(_zip((session, SESSION), (thumbs, b"thumbnails"))))
    assert files == [UploadedFile("session.yaml", SESSION)]


def test_only_one_top_folder_is_stripped() -> None:
    data = _zip(("a/b/session.yaml", SESSION))
    error = _refusal(data)
    assert "rig.zip: no session.yaml at the top of the archive (found: b/session.yaml)" in str(
        error
    )


def test_no_session_yaml_at_the_top_lists_what_was_found() -> None:
    members = [("a/b/session.yaml", SESSION)] + [(f"c/{k}.csv", b"1") for k in range(7)]
    error = _refusal(_zip(*members))
    assert str(error) == (
        "rig.zip: no session.yaml at the top of the archive "
        "(found: a/b/session.yaml c/0.csv c/1.csv c/2.csv c/3.csv ...)"
    )
    assert error.file is None


def test_an_archive_of_only_junk_has_no_session_yaml() -> None:
    error = _refusal(_zip(("__MACOSX/._x", b"j"), (".DS_Store", b"j")))
    assert "(found: nothing)" in str(error)


def test_names_are_case_sensitive() -> None:
    files = files_from_zip(io.BytesIO(_session_zip(**{"a.csv": b"1", "A.csv": b"2"})))
    assert [file.name for file in files] == ["session.yaml", "a.csv", "A.csv"]


# --- hostile members -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "reason"),
    [
        ("../evil.sh", "'..'"),
        ("sub/../../evil.sh", "'..'"),
        ("/abs/evil.sh", "absolute"),
        ("C:\\x", "backslash"),
        ("C:/x", "absolute"),
        ("\\\\server\\share\\x", "backslash"),
        ("tab\there", "control"),
        ("x" * 300, "300 bytes"),
    ],
)
def test_a_member_with_a_hostile_name_is_refused(name: str, reason: str) -> None:
    error = _refusal(_session_zip(**{name: b"payload"}))
    assert str(error).startswith(f"rig.zip: member {name!r} ") and reason in str(error)
    assert error.file == name


@pytest.mark.parametrize(
    ("kind", "said"),
    [
        (stat.S_IFLNK | 0o777, "a symbolic link"),
        (stat.S_IFCHR | 0o666, "a character device"),
        (stat.S_IFBLK | 0o660, "a block device"),
        (stat.S_IFIFO | 0o644, "a FIFO"),
        (stat.S_IFSOCK | 0o755, "a socket"),
    ],
)
def test_a_member_that_is_not_a_regular_file_is_refused(kind: int, said: str) -> None:
    data = _zip(("session.yaml", SESSION), (_info("data/link", kind), b"/etc/passwd"))
    error = _refusal(data)
    assert str(error) == (
        f"rig.zip: member 'data/link' is {said}; expected only regular files and folders"
    )


def test_a_symlinked_folder_entry_is_refused_even_as_junk() -> None:
    data = _zip(("session.yaml", SESSION), (_info("__MACOSX/x", stat.S_IFLNK | 0o777), b"/"))
    assert "symbolic link" in str(_refusal(data))


def test_an_encrypted_member_is_refused() -> None:
    data = _patch_central(_session_zip(**{"secret.csv": b"1,2"}), "secret.csv", flags=0x1)
    error = _refusal(data)
    assert str(error) == (
        "rig.zip: member 'secret.csv' is encrypted; expected an archive without a password"
    )


def test_a_name_given_twice_after_normalisation_is_refused() -> None:
    error = _refusal(_zip(("session.yaml", SESSION), ("d/a.csv", b"1"), ("./d//a.csv", b"2")))
    assert str(error) == (
        "rig.zip: member './d//a.csv' is given twice (also as 'd/a.csv'); expected each file once"
    )


def test_the_same_name_twice_is_refused() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # zipfile warns "Duplicate name"
        data = _zip(("session.yaml", SESSION), ("session.yaml", b"other: 1\n"))
    assert "given twice" in str(_refusal(data))


def test_a_name_that_is_a_file_and_a_folder_is_refused() -> None:
    error = _refusal(_session_zip(**{"log": b"1", "log/a.csv": b"2"}))
    assert "'log/a.csv' lies in 'log', which is also a file" in str(error)


def test_a_folder_entry_holding_data_is_refused() -> None:
    error = _refusal(_zip(("session.yaml", SESSION), (_info("hidden/", 0o40755), b"payload")))
    assert "is a folder holding 7 bytes" in str(error)


def test_more_files_than_the_limit_are_refused() -> None:
    limits = UploadLimits(max_files=3)
    three = [("session.yaml", SESSION), ("a", b"1"), ("b", b"2")]
    assert len(files_from_zip(io.BytesIO(_zip(*three)), limits)) == 3
    error = _refusal(_zip(*three, ("c", b"3")), limits)
    assert str(error) == "rig.zip: member 'c' is file 4; expected at most 3 files"


def test_folders_and_junk_do_not_count_as_files() -> None:
    limits = UploadLimits(max_files=2)
    data = _zip(
        ("s/session.yaml", SESSION),
        ("s/a", b"1"),
        ("s/.DS_Store", b"j"),
        (_info("s/d/", 0o40755), b""),
        ("__MACOSX/s/._a", b"j"),
    )
    assert [file.name for file in files_from_zip(io.BytesIO(data), limits)] == ["session.yaml", "a"]


def test_a_member_declared_beyond_the_file_limit_is_refused(rng: np.random.Generator) -> None:
    limits = UploadLimits(max_file_bytes=4096)
    assert files_from_zip(io.BytesIO(_session_zip(ok=rng.bytes(4096))), limits)[1].name == "ok"
    error = _refusal(_session_zip(big=rng.bytes(4097)), limits)
    assert str(error) == "rig.zip: member 'big' declares 4097 bytes; expected at most 4096"


def test_members_beyond_the_total_limit_are_refused(rng: np.random.Generator) -> None:
    limits = UploadLimits(max_total_bytes=10_000)
    parts = {f"part{k}": rng.bytes(3000) for k in range(4)}
    error = _refusal(_session_zip(**parts), limits)
    total = len(SESSION) + 4 * 3000
    assert str(error) == (
        f"rig.zip: member 'part3' takes the upload to {total} bytes; expected at most 10000 in all"
    )


def test_a_deflate_bomb_is_refused_by_its_ratio() -> None:
    zeros = bytes(50 * 2**20)  # 50 MiB of zeros deflate about 1000:1
    error = _refusal(_session_zip(**{"bomb.bin": zeros}))
    assert str(error).startswith("rig.zip: member 'bomb.bin' inflates ")
    assert "expected at most 200 (a zip bomb?)" in str(error)


def test_a_bomb_whose_header_overstates_its_compressed_size_is_refused() -> None:
    # declared 300 kB compressed for 50 MiB: ratio 175 passes, but the archive is ~50 kB
    zeros = bytes(50 * 2**20)
    data = _patch_central(_session_zip(**{"bomb.bin": zeros}), "bomb.bin", compressed=300_000)
    error = _refusal(data)
    assert str(error) == (
        f"rig.zip: member 'bomb.bin' declares 300000 compressed bytes in an archive of "
        f"{len(data)}; expected an intact zip archive"
    )


def test_a_small_member_of_zeros_is_not_a_bomb() -> None:
    # a constant column deflates beyond 200:1, yet is too small to be refused for it
    zeros = bytes(RATIO_FREE_BYTES)
    files = files_from_zip(io.BytesIO(_session_zip(**{"flat.csv": zeros})))
    assert files[1] == UploadedFile("flat.csv", zeros)


def test_a_header_that_understates_the_size_is_refused(rng: np.random.Generator) -> None:
    # forged central directory: 2 MiB of data declared as 100 bytes, well within the limit
    limits = UploadLimits(max_file_bytes=2**20)
    honest = _session_zip(**{"big.bin": rng.bytes(2 * 2**20)})
    error = _refusal(_patch_central(honest, "big.bin", uncompressed=100), limits)
    assert str(error).startswith("rig.zip: member 'big.bin' is corrupt or truncated (")


class _Unbounded(io.BytesIO):
    """A member stream that ignores its header's size (zipfile's own stops at it), and keeps
    how far it was read when closed."""

    read_to = -1

    def close(self) -> None:
        if not self.closed:
            self.read_to = self.tell()
        super().close()


def test_reading_stops_at_the_limit_whatever_the_header_says(
    monkeypatch: pytest.MonkeyPatch, rng: np.random.Generator
) -> None:
    limits = UploadLimits(max_file_bytes=3 * 2**20)
    declared = bytes(limits.max_file_bytes)  # as much as allowed, so the header passes
    data = _zip(("session.yaml", SESSION), ("big.bin", declared), deflate=False)
    served = []

    def open_unbounded(self: zipfile.ZipFile, info: zipfile.ZipInfo) -> _Unbounded:
        stream = _Unbounded(rng.bytes(64 * 2**20) if info.filename == "big.bin" else SESSION)
        served.append(stream)
        return stream

    monkeypatch.setattr(zipfile.ZipFile, "open", open_unbounded)
    error = _refusal(data, limits)
    assert str(error) == (
        f"rig.zip: member 'big.bin' holds {4 * 2**20} bytes; expected at most {3 * 2**20}"
    )
    assert served[-1].read_to == 4 * 2**20  # four 1 MiB chunks read of the 64 MiB, no more


def test_a_member_holding_more_than_declared_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    data = _session_zip(**{"log.csv": b"1,2\n"})
    monkeypatch.setattr(
        zipfile.ZipFile,
        "open",
        lambda self, info: io.BytesIO(SESSION if info.filename == "session.yaml" else b"1,2\n3"),
    )
    assert "holds more than the 4 bytes its header declares" in str(_refusal(data))


# --- damaged archives ----------------------------------------------------------------------


@pytest.mark.parametrize("data", [b"", b"PK\x03\x04 not really", b"session: x\n" * 100])
def test_a_file_that_is_not_a_zip_is_refused(data: bytes) -> None:
    error = _refusal(data)
    assert str(error).startswith("rig.zip: not a zip archive (")
    assert str(error).endswith("expected a .zip of a session folder")


def test_a_truncated_zip_is_refused(rng: np.random.Generator) -> None:
    data = _session_zip(**{"video.mp4": rng.bytes(20_000)})
    for cut in (len(data) // 2, len(data) - 10):
        assert "not a zip archive" in str(_refusal(data[:cut]))


@pytest.mark.parametrize("deflate", [False, True])
def test_a_flipped_byte_of_member_data_is_refused(deflate: bool, rng: np.random.Generator) -> None:
    text = b"".join(b"%d,%.6f\n" % (k, x) for k, x in enumerate(rng.normal(size=2000)))
    data = bytearray(_zip(("session.yaml", SESSION), ("log.csv", text), deflate=deflate))
    data[_data_offset(bytes(data), "log.csv") + 500] ^= 0x55
    error = _refusal(bytes(data))
    assert str(error).startswith("rig.zip: member 'log.csv' is corrupt or truncated (")
    assert str(error).endswith("); expected an intact zip archive")


def test_a_mis_stated_compressed_size_is_refused() -> None:
    data = _patch_central(_session_zip(**{"log.csv": b"1,2\n" * 500}), "log.csv", compressed=3)
    assert "'log.csv' is corrupt or truncated" in str(_refusal(data))


# --- individually uploaded files -----------------------------------------------------------


def test_check_files_normalises_drops_junk_and_strips_the_browser_folder() -> None:
    uploaded = [
        UploadedFile("wire-blocked/session.yaml", SESSION),
        UploadedFile("wire-blocked/.DS_Store", b"Bud1"),
        UploadedFile("wire-blocked/./video//cam.mp4", b"mp4"),
    ]
    assert check_files(uploaded) == [
        UploadedFile("session.yaml", SESSION),
        UploadedFile("video/cam.mp4", b"mp4"),
    ]


@pytest.mark.parametrize(
    ("files", "message"),
    [
        (
            [UploadedFile("session.yaml", SESSION), UploadedFile("../x", b"1")],
            "uploaded file '../x' has a '..' component; expected a path inside the session folder",
        ),
        (
            [
                UploadedFile("session.yaml", SESSION),
                UploadedFile("a", b"1"),
                UploadedFile("./a", b"2"),
            ],
            "uploaded file './a' is given twice (also as 'a'); expected each file once",
        ),
        (
            [UploadedFile("session.yaml", SESSION), UploadedFile("big", bytes(101))],
            "uploaded file 'big' holds 101 bytes; expected at most 100",
        ),
        (
            [UploadedFile("session.yaml", SESSION)] + [UploadedFile(f"{k}", b"1") for k in "abc"],
            "uploaded file 'c' is file 4; expected at most 3 files",
        ),
        (
            [UploadedFile("a/session.yaml", SESSION), UploadedFile("b/log.csv", b"1")],
            "no session.yaml at the top of the uploaded files (found: a/session.yaml b/log.csv)",
        ),
    ],
)
def test_check_files_applies_the_zip_rules(files: list[UploadedFile], message: str) -> None:
    limits = UploadLimits(max_files=3, max_file_bytes=100, max_total_bytes=150)
    with pytest.raises(UploadError) as caught:
        check_files(files, limits)
    assert str(caught.value) == message


def test_check_files_refuses_beyond_the_total_limit() -> None:
    limits = UploadLimits(max_total_bytes=100)
    files = [UploadedFile("session.yaml", bytes(60)), UploadedFile("log.csv", bytes(41))]
    with pytest.raises(UploadError, match="'log.csv' takes the upload to 101 bytes"):
        check_files(files, limits)
