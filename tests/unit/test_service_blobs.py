"""calib.service.blobs: blobs named by their SHA-256 (hashlib's, computed here), written once,
and session folders built from them whole or not at all; a session folder round-trips
through files_from_zip -> BlobStore.put -> materialize byte for byte."""

from __future__ import annotations

import errno
import hashlib
import io
import os
import stat
import zipfile
from pathlib import Path

import numpy as np
import pytest

from calib.errors import CalibError, UploadError
from calib.service import blobs
from calib.service.blobs import BlobStore, materialize
from calib.service.uploads import files_from_zip
from ingest.hashing import sha256_file

READ_ONLY = 0o444


def _tree(folder: Path) -> dict[str, str]:
    """Every file below FOLDER (posix relative name) -> its SHA-256."""
    return {
        path.relative_to(folder).as_posix(): sha256_file(path)
        for path in sorted(folder.rglob("*"))
        if path.is_file()
    }


@pytest.fixture
def store(tmp_path: Path) -> BlobStore:
    return BlobStore(tmp_path / "blobs")


# --- BlobStore ----------------------------------------------------------------------------


def test_put_stores_the_bytes_under_their_sha256(
    store: BlobStore, rng: np.random.Generator
) -> None:
    data = rng.bytes(10_000)
    digest = store.put(data)
    expected = hashlib.sha256(data).hexdigest()
    assert digest == expected
    path = store.root / "sha256" / expected[:2] / expected
    assert store.path(digest) == path and path.read_bytes() == data
    assert stat.S_IMODE(path.stat().st_mode) == READ_ONLY
    assert os.listdir(path.parent) == [expected]  # no temporary file left beside it


def test_put_of_the_empty_file(store: BlobStore) -> None:
    # the SHA-256 of no bytes, as published (FIPS 180-4 examples; `sha256sum /dev/null`)
    empty = "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
    assert store.put(b"") == empty
    assert store.path(empty) == store.root / "sha256" / "e3" / empty
    assert store.path(empty).read_bytes() == b""


def test_put_of_the_same_bytes_twice_writes_once(
    store: BlobStore, rng: np.random.Generator, monkeypatch: pytest.MonkeyPatch
) -> None:
    data = rng.bytes(4096)
    path = store.path(store.put(data))
    before = path.stat()
    os.utime(path, ns=(before.st_atime_ns, before.st_mtime_ns - 10**9))  # a second ago
    before = path.stat()

    def no_temporary_file(*args: object, **kwargs: object) -> None:
        raise AssertionError("put wrote a temporary file for a blob it already holds")

    monkeypatch.setattr(blobs.tempfile, "mkstemp", no_temporary_file)
    assert store.put(data) == path.name
    after = path.stat()
    assert (after.st_ino, after.st_mtime_ns, after.st_nlink) == (
        before.st_ino,
        before.st_mtime_ns,
        before.st_nlink,
    )


def test_put_does_not_replace_a_blob_stored_meanwhile(
    store: BlobStore, monkeypatch: pytest.MonkeyPatch
) -> None:
    # another worker stores the same bytes between put's check and its link
    data = b"t,F\n0,1.5\n"
    path = store.path(hashlib.sha256(data).hexdigest())
    path.parent.mkdir(parents=True)
    path.write_bytes(data)
    theirs = path.stat().st_ino
    monkeypatch.setattr(
        Path, "exists", lambda self: False if self == path else os.path.exists(self)
    )
    assert store.put(data) == path.name
    assert path.stat().st_ino == theirs and os.listdir(path.parent) == [path.name]


def test_put_renames_where_hard_links_are_refused(
    store: BlobStore, monkeypatch: pytest.MonkeyPatch
) -> None:
    def refuse(source: object, target: object) -> None:
        raise OSError(errno.EPERM, "Operation not permitted")

    monkeypatch.setattr(blobs.os, "link", refuse)
    path = store.path(store.put(b"session: x\n"))
    assert path.read_bytes() == b"session: x\n" and os.listdir(path.parent) == [path.name]
    assert stat.S_IMODE(path.stat().st_mode) == READ_ONLY


def test_contains_says_whether_a_blob_is_stored(store: BlobStore) -> None:
    digest = hashlib.sha256(b"a").hexdigest()
    assert digest not in store
    store.put(b"a")
    assert digest in store and hashlib.sha256(b"b").hexdigest() not in store


@pytest.mark.parametrize(
    "digest",
    [
        "",
        "a" * 63,
        "a" * 65,
        "A" * 64,  # uppercase: one blob would have two names
        "g" * 64,
        "../" + "a" * 61,
        "a" * 62 + "/x",
        "a" * 64 + "\n",
        None,
    ],
)
def test_a_malformed_digest_is_refused(store: BlobStore, digest: object) -> None:
    with pytest.raises(CalibError, match="expected 64 lowercase hex digits") as caught:
        store.path(digest)  # type: ignore[arg-type]
    assert isinstance(caught.value, ValueError) and "\n" not in str(caught.value)
    with pytest.raises(CalibError):
        digest in store  # noqa: B015  (the check itself is the test)


# --- materialize --------------------------------------------------------------------------


def test_materialize_builds_the_folder_of_read_only_links(
    store: BlobStore, tmp_path: Path, rng: np.random.Generator
) -> None:
    contents = {
        "session.yaml": b"session: s\n",
        "video/cam.mp4": rng.bytes(3000),
        "video/deep/er.csv": b"1\n",
        "copy.yaml": b"session: s\n",
    }
    listing = {name: store.put(data) for name, data in contents.items()}
    folder = materialize(store, listing, tmp_path / "sessions" / "s1")
    assert folder == tmp_path / "sessions" / "s1"
    assert _tree(folder) == {name: hashlib.sha256(d).hexdigest() for name, d in contents.items()}
    for name, digest in listing.items():
        placed = (folder / name).stat()
        assert stat.S_IMODE(placed.st_mode) == READ_ONLY
        assert placed.st_ino == store.path(digest).stat().st_ino  # a hard link, not a copy
    assert os.listdir(folder.parent) == ["s1"]  # the temporary sibling is gone


def test_materialize_copies_where_hard_links_are_refused(
    store: BlobStore, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    listing = {"session.yaml": store.put(b"session: s\n"), "a/b.csv": store.put(b"1,2\n")}

    def cross_device(source: object, target: object) -> None:
        raise OSError(errno.EXDEV, "Invalid cross-device link")

    monkeypatch.setattr(blobs.os, "link", cross_device)
    folder = materialize(store, listing, tmp_path / "s")
    assert _tree(folder) == {"session.yaml": listing["session.yaml"], "a/b.csv": listing["a/b.csv"]}
    for name, digest in listing.items():
        placed = (folder / name).stat()
        assert placed.st_ino != store.path(digest).stat().st_ino and placed.st_nlink == 1
        assert stat.S_IMODE(placed.st_mode) == READ_ONLY


def test_materialize_leaves_an_existing_folder_as_it_is(store: BlobStore, tmp_path: Path) -> None:
    folder = tmp_path / "s"
    folder.mkdir()
    (folder / "session.yaml").write_bytes(b"built before\n")
    before = (folder / "session.yaml").stat()
    listing = {"session.yaml": store.put(b"session: new\n"), "log.csv": store.put(b"1\n")}
    assert materialize(store, listing, folder) == folder
    assert _tree(folder) == {"session.yaml": hashlib.sha256(b"built before\n").hexdigest()}
    assert (folder / "session.yaml").stat().st_ino == before.st_ino
    assert sorted(os.listdir(tmp_path)) == ["blobs", "s"]


def test_materialize_refuses_a_file_where_the_folder_should_be(
    store: BlobStore, tmp_path: Path
) -> None:
    (tmp_path / "s").write_bytes(b"x")
    with pytest.raises(CalibError, match="is a file; expected a session folder"):
        materialize(store, {"session.yaml": store.put(b"a")}, tmp_path / "s")


@pytest.mark.parametrize(
    ("listing", "error", "message"),
    [
        ({"../escape": "present"}, UploadError, "has a '..' component"),
        ({"/etc/passwd": "present"}, UploadError, "is an absolute path"),
        ({"ok": "missing"}, CalibError, "is not in the store"),
        ({"ok": "F" * 64}, CalibError, "expected 64 lowercase hex digits"),
        ({"a": "present", "./a": "present"}, CalibError, "listed twice"),
        ({"a": "present", "a/b": "present"}, CalibError, "which is also a file"),
    ],
)
def test_a_bad_listing_leaves_nothing_behind(
    store: BlobStore, tmp_path: Path, listing: dict[str, str], error: type, message: str
) -> None:
    present = store.put(b"present")
    missing = hashlib.sha256(b"never stored").hexdigest()
    digests = {"present": present, "missing": missing}
    listing = {name: digests.get(digest, digest) for name, digest in listing.items()}
    with pytest.raises(error, match=message):
        materialize(store, listing, tmp_path / "out" / "s")
    assert not (tmp_path / "out").exists() or os.listdir(tmp_path / "out") == []
    assert not (tmp_path / "escape").exists()


def test_a_failure_while_building_leaves_no_folder(
    store: BlobStore, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    listing = {"session.yaml": store.put(b"s"), "b.csv": store.put(b"b"), "c.csv": store.put(b"c")}
    placed = []

    def place_two_then_fail(blob: Path, destination: Path) -> None:
        if len(placed) == 2:
            raise OSError(errno.ENOSPC, "No space left on device")
        placed.append(destination)
        os.link(blob, destination)

    monkeypatch.setattr(blobs, "_place", place_two_then_fail)
    with pytest.raises(OSError, match="No space left"):
        materialize(store, listing, tmp_path / "out" / "s")
    assert os.listdir(tmp_path / "out") == []  # neither the folder nor its half-built sibling
    assert all(store.path(digest).is_file() for digest in listing.values())  # blobs untouched


def test_a_folder_built_meanwhile_by_another_worker_is_kept(
    store: BlobStore, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "s"
    listing = {"session.yaml": store.put(b"session: s\n")}
    rename = os.rename

    def other_worker_first(source: Path, target: Path) -> None:
        monkeypatch.setattr(blobs.os, "rename", rename)  # the other worker's rename is plain
        materialize(
            store, {"session.yaml": listing["session.yaml"], "theirs": store.put(b"t")}, folder
        )
        rename(source, target)  # now onto a folder that is not empty: refused

    monkeypatch.setattr(blobs.os, "rename", other_worker_first)
    assert materialize(store, listing, folder) == folder
    assert sorted(_tree(folder)) == ["session.yaml", "theirs"]
    assert sorted(os.listdir(tmp_path)) == ["blobs", "s"]


# --- the round trip of a real session -----------------------------------------------------


def test_a_session_folder_round_trips_byte_for_byte(
    store: BlobStore, tmp_path: Path, rng: np.random.Generator
) -> None:
    """A session folder made here (the example sessions stay out of unit tests; the service
    test uploads a real one): text, random binary and a subfolder."""
    original = tmp_path / "wire-blocked"
    (original / "video").mkdir(parents=True)
    (original / "session.yaml").write_text("session: wire-blocked\ndevice: sma_wire\n")
    (original / "loadcell.tsv").write_text("time_ms\tF_V\n0\t0.12\n10\t0.13\n")
    (original / "video" / "cam.bin").write_bytes(rng.bytes(200_000))
    expected = _tree(original)
    assert "session.yaml" in expected and len(expected) >= 2
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(original.rglob("*")):  # zipped as a folder, as a lab would send it
            archive.write(path, f"wire-blocked/{path.relative_to(original).as_posix()}")
    buffer.seek(0)
    files = files_from_zip(buffer, archive="wire-blocked.zip")
    listing = {file.name: store.put(file.data) for file in files}
    assert listing == expected  # each digest put returned is the original file's SHA-256
    folder = materialize(store, listing, tmp_path / "sessions" / "copy")
    assert _tree(folder) == expected
    for name in expected:
        assert (folder / name).read_bytes() == (original / name).read_bytes()
