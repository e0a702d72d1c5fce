"""An uploaded session, validated as ``calib fit`` would read it, then stored.

The files are written to a scratch folder and read there: the manifest and every raw file it
names go through the same loaders as the command line, so a bad upload gets the command line's
one-line error (as an HTTP 422, with the file and key it names). A session with a video sensor
is checked up to its files (manifest, every file present and readable as the format says, the
video opened) but not tracked: tracking is the fit's work. Only then are the files stored as
blobs and the session materialised at ``DIR/sessions/ID``, ID being the sha256 of its listing
(name and content hash of every file), so the same upload twice is one session.
"""

from __future__ import annotations

import hashlib
import re
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from calib.errors import CalibError, UploadError, bad_input_errors
from calib.service.blobs import BlobStore, materialize
from calib.service.database import ServiceDB, UploadRecord, now
from calib.service.layout import ServiceLayout
from calib.service.uploads import UploadedFile
from ingest.manifest import MANIFEST_NAME, load_manifest, manifest_files

KEY = re.compile(r"[A-Za-z_][\w.\[\]{}-]*")
SPECIMEN = re.compile(r"[\w .,:/+#()-]{0,80}")


@dataclass(frozen=True)
class Accepted:
    record: UploadRecord
    created: bool


def session_id(files: Sequence[UploadedFile]) -> str:
    """sha256 over the sorted (name, sha256 of content) pairs: the session's identity."""
    digest = hashlib.sha256()
    for name, data in sorted((f.name, f.data) for f in files):
        digest.update(f"{name}\0{hashlib.sha256(data).hexdigest()}\n".encode())
    return digest.hexdigest()


def rejection(error: Exception, scratch: Path, names: Sequence[str]) -> UploadError:
    """The loader's message with the scratch folder taken out, and the file and key it names
    (``loadcell.tsv: line 12: ...`` -> file loadcell.tsv; ``session.yaml: sensors.x: ...``
    -> key sensors.x)."""
    message = str(error)
    for prefix in (f"{scratch.resolve()}/", f"{scratch}/"):
        message = message.replace(prefix, "")
    head, _, rest = message.partition(": ")
    file = head if head in names else None
    key = None
    if file is not None:
        second, _, _ = rest.partition(": ")
        if KEY.fullmatch(second) and not second.startswith("line"):
            key = second
    return UploadError(message, file=file, key=key)


def _check_session(folder: Path, names: Sequence[str]) -> tuple[str, str, str]:
    """Read the session in ``folder`` as the fit would; returns its session, device and
    description fields."""
    from ingest.session import load_session

    manifest_path = folder / MANIFEST_NAME
    try:
        manifest = load_manifest(manifest_path)
        for path in manifest_files(manifest_path, manifest):
            if not path.resolve().is_relative_to(folder.resolve()):
                raise CalibError(f"{MANIFEST_NAME}: names {path}, which is not in the upload")
        if any(sensor.format == "video" for sensor in manifest.sensors.values()):
            _check_videos(folder, manifest)
        else:
            load_session(folder)
    except bad_input_errors() as error:
        raise rejection(error, folder, names) from None
    return manifest.session, manifest.device, manifest.description


def _check_videos(folder: Path, manifest: object) -> None:
    """Every video of the manifest opens and has frames (tracking waits for the fit)."""
    import cv2

    for name, sensor in manifest.sensors.items():  # type: ignore[attr-defined]
        if sensor.format != "video":
            continue
        capture = cv2.VideoCapture(str(folder / sensor.file))
        try:
            if not capture.isOpened() or not capture.read()[0]:
                raise CalibError(
                    f"{sensor.file}: sensors.{name}: not a video OpenCV can decode "
                    "(expected e.g. an mp4 or avi file)"
                )
        finally:
            capture.release()


def accept_session(
    layout: ServiceLayout,
    db: ServiceDB,
    files: Sequence[UploadedFile],
    *,
    uploader: str,
    specimen: str = "",
) -> Accepted:
    """Validate, store and record an upload (the files checked already by
    ``calib.service.uploads``); the same files again return the first record."""
    if not SPECIMEN.fullmatch(specimen):
        raise UploadError(
            f"specimen '{specimen[:40]}': expected up to 80 letters, digits, spaces or .,:/+#()-",
            key="specimen",
        )
    ident = session_id(files)
    known = db.upload(ident)
    if known is not None:
        return Accepted(known, created=False)
    names = [f.name for f in files]
    scratch_parent = layout.scratch
    scratch_parent.mkdir(exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix="upload-", dir=scratch_parent))
    try:
        for item in files:
            target = scratch / item.name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(item.data)
        name, device, description = _check_session(scratch, names)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    store = BlobStore(layout.blobs)
    listing = {item.name: store.put(item.data) for item in files}
    materialize(store, listing, layout.session_folder(ident))
    record = UploadRecord(
        session_id=ident,
        name=name,
        device=device,
        specimen=specimen.strip(),
        description=description,
        files=len(files),
        bytes=sum(len(f.data) for f in files),
        listing=listing,
        uploaded=now(),
        uploader=uploader,
    )
    kept, created = db.add_upload(record)
    return Accepted(kept, created)
