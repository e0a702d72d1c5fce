"""An uploaded recording session (one zip, or loose files) -> a checked list of files.

A lab rig uploads a session folder: ``session.yaml`` plus its raw files. Nothing from an upload
reaches the disk before it has passed here: every name is a plain relative path inside the
session folder (no absolute path, no ``..``, no backslash, no control character), a zip member
is a regular file (no symlink, device, FIFO or socket) and not encrypted, and the sizes stay
within :class:`UploadLimits`, both as declared by the zip headers and as actually read, so a
lying header or a zip bomb stops at the limit. The junk Finder and Explorer add is dropped, a
single top folder (someone zipped the session folder itself) is stripped, and ``session.yaml``
must then be at the top. Each refusal is one :class:`UploadError` line naming the archive and the
member and saying what was expected. Pure: no HTTP, no database, nothing written.
"""

from __future__ import annotations

import io
import lzma
import os
import re
import stat
import struct
import unicodedata
import zipfile
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from calib.errors import CalibError, UploadError

__all__ = [
    "SESSION_FILE",
    "UploadError",
    "UploadLimits",
    "UploadedFile",
    "check_files",
    "check_name",
    "files_from_zip",
]

SESSION_FILE = "session.yaml"
MAX_COMPONENT_BYTES = 255  # a file name's limit on ext4, XFS, APFS and NTFS (UTF-8 bytes)
# Below this size a member is not checked for its compression ratio: a few kB of a constant
# column deflate beyond 200:1, and a member this small cannot be a bomb (the byte limits hold).
RATIO_FREE_BYTES = 1 << 20
_CHUNK_BYTES = 1 << 20  # a member is read in 1 MiB pieces, so a lying header stops at the limit
_FOUND_SHOWN = 5  # names listed when session.yaml is not at the top
# Finder's resource forks and view settings, Explorer's thumbnail cache: never session data.
_JUNK_FOLDERS = frozenset({"__MACOSX"})
_JUNK_FILES = frozenset({".ds_store", "thumbs.db"})  # compared case-folded
_DRIVE = re.compile(r"[A-Za-z]:")  # "C:" at the start of a name: a Windows drive
_ENCRYPTED = 0x1  # general-purpose flag bit 0 of a zip member: encrypted (zip spec 4.4.4)
_KINDS = {
    stat.S_IFLNK: "a symbolic link",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFIFO: "a FIFO",
    stat.S_IFSOCK: "a socket",
}
# what zipfile raises on a damaged archive (zlib/lzma: bad compressed data; EOFError: cut
# short; NotImplementedError: an unknown compression method; struct.error: a cut header)
_DAMAGE = (
    zipfile.BadZipFile,
    zlib.error,
    lzma.LZMAError,
    EOFError,
    NotImplementedError,
    struct.error,
    OSError,
)


@dataclass(frozen=True)
class UploadLimits:
    """What one upload may hold: files, bytes per file, bytes in all, and compression ratio."""

    max_files: int = 1000
    max_file_bytes: int = 256 * 2**20
    max_total_bytes: int = 256 * 2**20
    max_ratio: float = 200.0  # uncompressed/compressed size of a zip member: a zip bomb beyond

    def __post_init__(self) -> None:
        for field, value, least in (
            ("max_files", self.max_files, 1),
            ("max_file_bytes", self.max_file_bytes, 0),
            ("max_total_bytes", self.max_total_bytes, 0),
            ("max_ratio", self.max_ratio, 1),
        ):
            if not value >= least:  # also refuses NaN
                raise CalibError(f"UploadLimits.{field} = {value!r}; expected at least {least}")


@dataclass(frozen=True)
class UploadedFile:
    """One file of a session: its name relative to the session folder (posix) and its bytes."""

    name: str  # normalised posix path relative to the session folder, e.g. "video/cam.mp4"
    data: bytes


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _name_error(name: str, *, folder: bool = False) -> str | None:
    """Why NAME is not a relative path inside the session folder, or None when it is."""
    if not name:
        return "is empty; expected a relative path such as 'session.yaml'"
    if any(unicodedata.category(char) == "Cc" for char in name):
        return "holds a control character; expected printable characters only"
    if "\\" in name:
        return "holds a backslash; expected '/' between folders (a posix relative path)"
    if name.startswith("/") or _DRIVE.match(name):
        return "is an absolute path; expected a path relative to the session folder"
    parts = name.split("/")
    if ".." in parts:
        return "has a '..' component; expected a path inside the session folder"
    for part in parts:
        try:
            size = len(part.encode("utf-8"))
        except UnicodeEncodeError:
            return "is not valid UTF-8; expected a name in UTF-8"
        if size > MAX_COMPONENT_BYTES:
            return f"has a component of {size} bytes; expected at most {MAX_COMPONENT_BYTES}"
    if not folder and not [part for part in parts if part not in ("", ".")]:
        return "names no file; expected a relative path such as 'session.yaml'"
    return None


def _normalised(name: str, where: str, *, folder: bool = False) -> str:
    """NAME as a normalised posix relative path, or an UploadError saying WHERE it came from.

    A FOLDER may normalise to "" (a zip's "./" entry names the session folder itself).
    """
    reason = _name_error(name, folder=folder)
    if reason is not None:
        raise UploadError(f"{where} {name!r} {reason}", file=name)
    return "/".join(part for part in name.split("/") if part not in ("", "."))


def check_name(name: str) -> str:
    """The normalised form of NAME (``./a//b`` -> ``a/b``), a path inside the session folder.

    Raises
    ------
    UploadError
        An empty or absolute name (``/etc/x``, ``C:\\x``, ``\\\\server\\x``), a ``..``
        component, a backslash, a control character, or a component over 255 bytes.
    """
    return _normalised(name, "file")


def _is_junk(name: str) -> bool:
    """Whether NAME (normalised) is the litter of a Mac or Windows zip or folder upload."""
    parts = name.split("/")
    return parts[0] in _JUNK_FOLDERS or parts[-1].casefold() in _JUNK_FILES


def _check_listing(names: Iterable[tuple[str, str]], where: str) -> None:
    """Refuse a normalised name given twice, or used both as a file and as a folder.

    NAMES are (normalised, as uploaded) pairs; WHERE prefixes the message ("upload.zip: member").
    """
    seen: dict[str, str] = {}
    for name, original in names:
        if name in seen:
            raise UploadError(
                f"{where} {original!r} is given twice (also as {seen[name]!r}); "
                "expected each file once",
                file=original,
            )
        seen[name] = original
    for name, original in seen.items():
        parts = name.split("/")
        for depth in range(1, len(parts)):
            folder = "/".join(parts[:depth])
            if folder in seen:
                raise UploadError(
                    f"{where} {original!r} lies in {folder!r}, which is also a file; "
                    "expected a name to be a file or a folder, not both",
                    file=original,
                )


def _session_folder(files: list[UploadedFile], missing: str) -> list[UploadedFile]:
    """FILES with a common top folder stripped; refuse them without a top-level session.yaml.

    MISSING is the message then, to which the names found are added.
    """
    tops = {file.name.split("/")[0] for file in files}
    if len(tops) == 1 and all("/" in file.name for file in files):
        cut = len(tops.pop()) + 1
        files = [UploadedFile(file.name[cut:], file.data) for file in files]
    if any(file.name == SESSION_FILE for file in files):
        return files
    names = sorted(
        (file.name for file in files),
        key=lambda name: (name.rsplit("/", 1)[-1] != SESSION_FILE, name.count("/"), name),
    )
    found = " ".join(names[:_FOUND_SHOWN]) if names else "nothing"
    more = " ..." if len(names) > _FOUND_SHOWN else ""
    raise UploadError(f"{missing} (found: {found}{more})")


def _check_count(count: int, limits: UploadLimits, where: str, name: str) -> None:
    if count > limits.max_files:
        raise UploadError(
            f"{where} {name!r} is file {count}; expected at most {limits.max_files} files",
            file=name,
        )


def _check_size(
    size: int, total: int, limits: UploadLimits, where: str, name: str, how: str
) -> None:
    """Refuse a file of SIZE bytes (HOW: "declares", "holds") taking the upload to TOTAL."""
    if size > limits.max_file_bytes:
        raise UploadError(
            f"{where} {name!r} {how} {size} bytes; expected at most {limits.max_file_bytes}",
            file=name,
        )
    if total > limits.max_total_bytes:
        raise UploadError(
            f"{where} {name!r} takes the upload to {total} bytes; "
            f"expected at most {limits.max_total_bytes} in all",
            file=name,
        )


def _check_ratio(size: int, compressed: int, limits: UploadLimits, where: str, name: str) -> None:
    """Refuse SIZE bytes inflated from COMPRESSED beyond the ratio limit (a zip bomb)."""
    if size > RATIO_FREE_BYTES and size > limits.max_ratio * max(compressed, 1):
        raise UploadError(
            f"{where} {name!r} inflates {compressed} bytes to {size} "
            f"(ratio {size / max(compressed, 1):.0f}); expected at most {limits.max_ratio:g} "
            "(a zip bomb?)",
            file=name,
        )


def _member_kind(info: zipfile.ZipInfo) -> str | None:
    """What a zip member other than a regular file or folder is (its unix mode), else None."""
    mode = info.external_attr >> 16
    kind = stat.S_IFMT(mode)
    if kind in (0, stat.S_IFREG, stat.S_IFDIR):  # 0: no unix mode (a DOS or Windows zip)
        return None
    return _KINDS.get(kind, f"of unix file type {kind:#o}")


def _check_member(info: zipfile.ZipInfo, where: str) -> tuple[str, bool]:
    """The normalised name of a zip member and whether it is a folder entry; refused when it
    is not a plain file or folder."""
    is_folder = info.filename.endswith("/") or stat.S_ISDIR(info.external_attr >> 16)
    name = _normalised(info.filename, where, folder=is_folder)
    kind = _member_kind(info)
    if kind is not None:
        raise UploadError(
            f"{where} {info.filename!r} is {kind}; expected only regular files and folders",
            file=info.filename,
        )
    if info.flag_bits & _ENCRYPTED:
        raise UploadError(
            f"{where} {info.filename!r} is encrypted; expected an archive without a password",
            file=info.filename,
        )
    if is_folder and info.file_size:
        raise UploadError(
            f"{where} {info.filename!r} is a folder holding {info.file_size} bytes; "
            "expected a folder entry to be empty",
            file=info.filename,
        )
    return name, is_folder


def _archive_bytes(source: BinaryIO | Path) -> int:
    """The size of the archive SOURCE (a path, or a stream left where it was)."""
    if isinstance(source, str | os.PathLike):
        return os.stat(source).st_size
    position = source.tell()
    end = source.seek(0, io.SEEK_END)
    source.seek(position)
    return end


def _members(
    archive_file: zipfile.ZipFile, archive_bytes: int, limits: UploadLimits, where: str
) -> list[tuple[zipfile.ZipInfo, str]]:
    """The members to read, with their normalised names, all headers checked before any read.

    A compressed size beyond the archive's own (ARCHIVE_BYTES) is forged: it would hide a zip
    bomb's ratio, and zipfile would read on into the next members.
    """
    members = []
    total = 0
    for info in archive_file.infolist():
        name, is_folder = _check_member(info, where)
        if is_folder or _is_junk(name):
            continue
        members.append((info, name))
        _check_count(len(members), limits, where, info.filename)
        total += info.file_size
        _check_size(info.file_size, total, limits, where, info.filename, "declares")
        if info.compress_size > archive_bytes:
            raise UploadError(
                f"{where} {info.filename!r} declares {info.compress_size} compressed bytes in an "
                f"archive of {archive_bytes}; expected an intact zip archive",
                file=info.filename,
            )
        _check_ratio(info.file_size, info.compress_size, limits, where, info.filename)
    _check_listing(((name, info.filename) for info, name in members), where)
    return members


def _read_member(
    archive_file: zipfile.ZipFile,
    info: zipfile.ZipInfo,
    total: int,
    limits: UploadLimits,
    where: str,
) -> bytes:
    """The bytes of one member, read in chunks and stopped as soon as a limit is passed.

    TOTAL is what the members before it held. The declared size was checked already; this
    counts what the data really inflate to, which a forged header does not bound.
    """
    chunks = []
    size = 0
    try:
        with archive_file.open(info) as stream:
            while chunk := stream.read(_CHUNK_BYTES):
                size += len(chunk)
                _check_size(size, total + size, limits, where, info.filename, "holds")
                _check_ratio(size, info.compress_size, limits, where, info.filename)
                if size > info.file_size:
                    raise UploadError(
                        f"{where} {info.filename!r} holds more than the {info.file_size} bytes "
                        "its header declares; expected an intact zip archive",
                        file=info.filename,
                    )
                chunks.append(chunk)
    except _DAMAGE as error:
        raise UploadError(
            f"{where} {info.filename!r} is corrupt or truncated ({_one_line(error)}); "
            f"expected an intact zip archive",
            file=info.filename,
        ) from None
    return b"".join(chunks)


def files_from_zip(
    source: BinaryIO | Path,
    limits: UploadLimits = UploadLimits(),  # noqa: B008  (frozen: a shared default is safe)
    *,
    archive: str = "upload.zip",
) -> list[UploadedFile]:
    """The files of the session folder zipped in SOURCE (an open binary stream or a path).

    Parameters
    ----------
    source
        The zip archive, seekable.
    limits
        The counts and sizes refused beyond.
    archive
        The name the uploader gave the archive, for the messages.

    Returns
    -------
    list of UploadedFile
        In archive order, names normalised, with folder entries, ``__MACOSX/``, ``.DS_Store``
        and ``Thumbs.db`` left out and a single top folder stripped.

    Raises
    ------
    UploadError
        Not a zip, truncated or corrupt (CRC); a bad name (see :func:`check_name`), a symlink,
        device, FIFO or socket, an encrypted member, a name given twice; more files or bytes
        than LIMITS allow, declared or read; a ratio beyond ``limits.max_ratio``; no
        ``session.yaml`` at the top.
    """
    where = f"{archive}: member"
    try:
        archive_bytes = _archive_bytes(source)
        archive_file = zipfile.ZipFile(source)
    except (*_DAMAGE, UnicodeDecodeError) as error:
        raise UploadError(
            f"{archive}: not a zip archive ({_one_line(error)}); expected a .zip of a session "
            "folder"
        ) from None
    with archive_file:
        files = []
        total = 0
        for info, name in _members(archive_file, archive_bytes, limits, where):
            data = _read_member(archive_file, info, total, limits, where)
            total += len(data)
            files.append(UploadedFile(name, data))
    return _session_folder(files, f"{archive}: no {SESSION_FILE} at the top of the archive")


def check_files(
    files: Sequence[UploadedFile],
    limits: UploadLimits = UploadLimits(),  # noqa: B008  (frozen: a shared default is safe)
) -> list[UploadedFile]:
    """Individually uploaded FILES checked as a zip's members are, with names normalised.

    The same name rules, duplicate check, limits, junk left out (a browser's folder upload
    brings ``.DS_Store`` too), single top folder stripped and top-level ``session.yaml``.

    Raises
    ------
    UploadError
        As :func:`files_from_zip`, for the rules that apply to plain files.
    """
    where = "uploaded file"
    checked = []
    listing = []  # (normalised, as uploaded)
    total = 0
    for file in files:
        name = _normalised(file.name, where)
        if _is_junk(name):
            continue
        checked.append(UploadedFile(name, file.data))
        listing.append((name, file.name))
        _check_count(len(checked), limits, where, file.name)
        total += len(file.data)
        _check_size(len(file.data), total, limits, where, file.name, "holds")
    _check_listing(listing, where)
    return _session_folder(checked, f"no {SESSION_FILE} at the top of the uploaded files")
