"""The copies of third-party files in tests/data/external: licensed, unmodified, small."""

from __future__ import annotations

import hashlib

import pytest
from smacal_testing import COPIED_EXTERNAL, NOT_COPIED, SHARED_EXTERNAL

MAX_FILE_BYTES = 5 * 1024 * 1024  # the developer guide: no video (or any file) over 5 MB in git
FOLDERS = sorted(p for p in COPIED_EXTERNAL.iterdir() if p.is_dir())
COPIES = sorted(
    p
    for p in COPIED_EXTERNAL.rglob("*")
    if p.is_file() and p.parent != COPIED_EXTERNAL and p.name not in ("LICENSE", "SOURCES.md")
)


def sha256(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.parametrize("folder", FOLDERS, ids=lambda p: p.name)
def test_every_copied_folder_carries_its_licence_and_origin(folder) -> None:
    assert folder.name not in NOT_COPIED  # no licence stated, or copyleft: never copied
    assert (folder / "LICENSE").is_file() and (folder / "SOURCES.md").is_file()
    assert "Origin: github.com/" in (folder / "SOURCES.md").read_text(encoding="utf-8")


def test_no_copied_file_is_large() -> None:
    assert COPIES and max(p.stat().st_size for p in COPIES) <= MAX_FILE_BYTES


@pytest.mark.skipif(not SHARED_EXTERNAL.is_dir(), reason="needs ../shared to compare the copies")
@pytest.mark.parametrize("copy", COPIES, ids=lambda p: p.relative_to(COPIED_EXTERNAL).as_posix())
def test_copy_is_byte_identical_to_the_shared_file(copy) -> None:
    assert sha256(copy) == sha256(SHARED_EXTERNAL / copy.relative_to(COPIED_EXTERNAL))
