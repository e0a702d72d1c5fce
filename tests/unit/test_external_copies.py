"""The copies of third-party files in tests/data/external: licensed, unmodified, small.

SHA256SUMS (``sha256sum`` format) holds the digest of each original in ../shared/data/external,
taken when it was copied: the copies are checked against it everywhere, and the digests against
the originals where ../shared is present.
"""

from __future__ import annotations

import hashlib

import pytest
from smacal_testing import COPIED_EXTERNAL, NOT_COPIED, SHARED_EXTERNAL

MAX_FILE_BYTES = 5 * 1024 * 1024  # the developer guide: no video (or any file) over 5 MB in git
FOLDERS = sorted(p for p in COPIED_EXTERNAL.iterdir() if p.is_dir())
COPIES = sorted(
    p.relative_to(COPIED_EXTERNAL).as_posix()
    for p in COPIED_EXTERNAL.rglob("*")
    if p.is_file() and p.parent != COPIED_EXTERNAL and p.name not in ("LICENSE", "SOURCES.md")
)
SUMS = dict(
    reversed(line.split("  ", 1))
    for line in (COPIED_EXTERNAL / "SHA256SUMS").read_text(encoding="utf-8").splitlines()
)


def sha256(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.parametrize("folder", FOLDERS, ids=lambda p: p.name)
def test_every_copied_folder_carries_its_licence_and_origin(folder) -> None:
    assert folder.name not in NOT_COPIED  # no licence stated, or copyleft: never copied
    assert (folder / "LICENSE").is_file() and (folder / "SOURCES.md").is_file()
    assert "Origin: github.com/" in (folder / "SOURCES.md").read_text(encoding="utf-8")


def test_no_copied_file_is_large() -> None:
    assert COPIES and max((COPIED_EXTERNAL / c).stat().st_size for c in COPIES) <= MAX_FILE_BYTES


def test_every_copy_is_listed_with_the_digest_of_its_original() -> None:
    assert sorted(SUMS) == COPIES
    changed = [c for c in COPIES if sha256(COPIED_EXTERNAL / c) != SUMS[c]]
    assert changed == []


@pytest.mark.skipif(not SHARED_EXTERNAL.is_dir(), reason="needs ../shared to read the originals")
def test_the_digests_are_those_of_the_originals() -> None:
    changed = [c for c in COPIES if sha256(SHARED_EXTERNAL / c) != SUMS[c]]
    assert changed == []
