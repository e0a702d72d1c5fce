"""SHA-256 of raw input files, so every result can name exactly what it was computed from."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

_CHUNK_BYTES = 1 << 20  # 1 MiB: large recordings are hashed without loading them whole


@dataclass(frozen=True)
class InputFile:
    """One file a result depends on: its resolved absolute path and SHA-256 (hex digest)."""

    path: str
    sha256: str


def sha256_file(path: str | Path) -> str:
    """Return the hex SHA-256 digest of the file at ``path``, read in chunks.

    The file is opened read-only; it is never changed.
    """
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        while chunk := stream.read(_CHUNK_BYTES):
            digest.update(chunk)
    return digest.hexdigest()
