"""Content-addressed storage of uploaded files, and session folders built from it.

A blob is stored once under its SHA-256, ``root/sha256/ab/<64 hex>``, read-only: the same
recording uploaded twice takes its space once, and a digest names exactly the bytes a result was
computed from. A blob appears whole or not at all (written to a temporary file beside it,
fsynced, then linked into place), and an existing blob is never written again.
:func:`materialize` turns a listing (name -> digest) back into a session folder the readers can
open, of hard links where the file system allows, built aside and renamed into place.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
import shutil
import stat
import tempfile
from collections.abc import Mapping
from pathlib import Path

from calib.errors import CalibError
from calib.service.uploads import check_name
from ingest.atomic_file import fsync_directory

__all__ = ["BlobStore", "materialize"]

_DIGEST = re.compile(r"[0-9a-f]{64}")
READ_ONLY = stat.S_IRUSR | stat.S_IRGRP | stat.S_IROTH  # 0o444: a blob, and each file linked to it


class BlobStore:
    """Files stored by content under ROOT: ``root/sha256/<first 2 hex>/<64 hex>``, read-only."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)

    def path(self, digest: str) -> Path:
        """Where the blob of DIGEST lives (whether stored or not).

        Raises
        ------
        CalibError
            DIGEST is not 64 lowercase hex digits (a SHA-256).
        """
        if not isinstance(digest, str) or not _DIGEST.fullmatch(digest):
            raise CalibError(f"blob digest {digest!r}: expected 64 lowercase hex digits (SHA-256)")
        return self.root / "sha256" / digest[:2] / digest

    def __contains__(self, digest: str) -> bool:
        """Whether the blob of DIGEST is stored (a malformed DIGEST is a CalibError)."""
        return self.path(digest).is_file()

    def put(self, data: bytes) -> str:
        """Store DATA and return its SHA-256 (hex). Nothing is written when it is stored already.

        The bytes go to a temporary file in the blob's folder, are fsynced, made read-only and
        hard-linked to the blob's name, which fails rather than replace a blob stored meanwhile
        (a rename where the file system has no hard links).
        """
        digest = hashlib.sha256(data).hexdigest()
        target = self.path(digest)
        if target.exists():
            return digest
        target.parent.mkdir(parents=True, exist_ok=True)
        handle, name = tempfile.mkstemp(prefix=f".{digest[:8]}.", suffix=".tmp", dir=target.parent)
        temporary = Path(name)
        try:
            with os.fdopen(handle, "wb") as stream:
                stream.write(data)
                stream.flush()
                os.fsync(stream.fileno())
            os.chmod(temporary, READ_ONLY)
            try:
                os.link(temporary, target)
            except FileExistsError:  # stored by another writer meanwhile: the same bytes
                pass
            except OSError:  # no hard links here (FAT, some network shares): rename instead
                if not target.exists():
                    os.replace(temporary, target)
        finally:
            temporary.unlink(missing_ok=True)
        fsync_directory(target.parent)
        return digest


def _place(blob: Path, destination: Path) -> None:
    """Hard-link BLOB at DESTINATION, or copy it where a link is refused; read-only either way."""
    try:
        os.link(blob, destination)
    except OSError:  # another file system, no hard links, or the blob's link count at its cap
        shutil.copyfile(blob, destination)
    if stat.S_IMODE(destination.stat().st_mode) != READ_ONLY:
        os.chmod(destination, READ_ONLY)


def materialize(store: BlobStore, listing: Mapping[str, str], folder: Path) -> Path:
    """Build FOLDER holding each ``name -> digest`` of LISTING from STORE, and return it.

    The files are hard links to the blobs where possible (copies otherwise), read-only. The
    folder is built in a temporary sibling and renamed into place, so nobody sees it half-built;
    an existing FOLDER is left as it is (the caller names it by its content).

    Raises
    ------
    UploadError
        A name of LISTING that is not a relative path inside the folder (see ``check_name``).
    CalibError
        A name listed twice (after normalisation) or used both as a file and as a folder; a
        malformed digest or one not in STORE; a file where FOLDER should be. Nothing is left.
    """
    folder = Path(folder)
    if folder.is_dir():
        return folder
    if folder.exists():
        raise CalibError(f"{folder}: is a file; expected a session folder (or nothing) there")
    names: dict[str, str] = {}
    for given, digest in listing.items():
        name = check_name(given)
        if name in names:
            raise CalibError(f"{folder}: file {given!r} is listed twice; expected each file once")
        names[name] = digest
    blobs = {}
    for name, digest in names.items():
        blob = store.path(digest)
        if not blob.is_file():
            raise CalibError(f"{folder}: file {name!r}: blob {digest} is not in the store")
        blobs[name] = blob
    for name in names:
        parts = name.split("/")
        for depth in range(1, len(parts)):
            if "/".join(parts[:depth]) in names:
                raise CalibError(
                    f"{folder}: file {name!r} lies in {'/'.join(parts[:depth])!r}, which is "
                    "also a file; expected a name to be a file or a folder, not both"
                )
    folder.parent.mkdir(parents=True, exist_ok=True)
    building = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", suffix=".tmp", dir=folder.parent))
    try:
        for name, blob in blobs.items():
            destination = building / name
            destination.parent.mkdir(parents=True, exist_ok=True)
            _place(blob, destination)
        os.chmod(building, 0o755)  # mkdtemp makes it 0700
        try:
            os.rename(building, folder)
        except OSError:
            if not folder.is_dir():
                raise
            # built meanwhile by another worker from the same listing: keep theirs
    finally:
        with contextlib.suppress(FileNotFoundError):
            shutil.rmtree(building)
    fsync_directory(folder.parent)
    return folder
