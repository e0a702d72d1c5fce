"""Numba's on-disk cache, kept per environment and outside the source tree; never a failed run.

What. ``configure()`` runs from ``calib/__init__.py``: every application path (the ``calib``
command, batch workers on a pool or a Dask cluster, the tests' conftest) imports calib before
``models``, ``ingest`` and ``vision`` (the packages with ``numba.njit(cache=True)`` kernels)
import numba (numba reads ``NUMBA_CACHE_DIR`` when it is imported, and a kernel's cache folder
is fixed when its module is imported):

- Unless the user set ``NUMBA_CACHE_DIR``, it is set to this environment's folder,
  ``$XDG_CACHE_HOME/smacal/numba/<key>`` (default ``~/.cache/smacal/numba/<key>``); ``<key>``
  hashes sys.prefix, the Python build, the numba and llvmlite versions and the machine
  (``environment()``), so two environments sharing one tree never read each other's entries.
- If that folder cannot be created or written, numba caches into a private temporary folder
  removed at exit: every run compiles, as without a cache, through numba's documented setting
  (numba has no switch that turns ``cache=True`` off).
- Once numba is imported, a failing cache load or save (garbage or a truncated ``.nbi``/``.nbc``,
  the ``ReferenceError`` of issue 11, a file that cannot be replaced) is a ``NumbaWarning`` (one
  per folder and kind of error), not an exception: the function is compiled in memory and its
  index is reset, so the next run writes a clean one. So is a kernel for which numba finds no
  writable cache folder at all (numba's ``RuntimeError: no locator available`` on import).

Why (issue 11). By default numba caches in ``__pycache__`` beside the source, an index per
function keyed by the source's content hash, so every environment running a tree (two venvs, a
``cp -a`` copy) shares those files: an index written by another numba version is dropped and
rewritten by each, and index keys holding jitted functions passed as arguments (their types
keep only a weak reference, and a new dispatcher per process never matches an old key) grew by
one entry per run. Loading such an index rebuilds a dispatcher per old entry, kept alive only by
numba's last ``NUMBA_FUNCTION_CACHE_SIZE`` (128) rebuilt functions; past that, saving the index
raises ``ReferenceError: underlying object has vanished``. Numba 0.68 turns only Windows'
EACCES into a miss: on POSIX every load or save error (``UnpicklingError``, ``EOFError``,
``ReferenceError``, ``OSError``) propagates out of the call, and a function with no writable
cache folder anywhere is a ``RuntimeError`` when its module is imported.

Where. Setting a process-wide environment variable and guarding numba is the application's
decision, not a library's: ``models``, ``ingest`` and ``vision`` (which may not import calib)
stay free of it, and a program that imports them alone keeps numba's own defaults.
"""

from __future__ import annotations

import atexit
import hashlib
import importlib.util
import json
import os
import platform
import shutil
import sys
import tempfile
import warnings
from importlib import metadata
from pathlib import Path
from typing import Any

# "<pid>:<folder>": the NUMBA_CACHE_DIR configure() set, and in which process. A child process
# (another environment, perhaps) inherits both variables and so recomputes its own folder.
MARK = "SMACAL_NUMBA_CACHE_DIR"


def _version(distribution: str) -> str:
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return "none"


def environment() -> dict[str, str]:
    """What a compiled function depends on besides its source: the cache key's fields."""
    return {
        "prefix": os.path.realpath(sys.prefix),
        "python": sys.version,
        "implementation": sys.implementation.cache_tag or sys.implementation.name,
        "numba": _version("numba"),  # read from the installed metadata: numba is not imported
        "llvmlite": _version("llvmlite"),
        "machine": platform.machine(),
        "system": platform.system(),
    }


def environment_key(fields: dict[str, str] | None = None) -> str:
    """This environment's folder name: readable versions, then a hash of all the fields."""
    fields = environment() if fields is None else fields
    digest = hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()[:16]
    python = fields["python"].split()[0]
    return f"py{python}-numba{fields['numba']}-{digest}"


def cache_root() -> Path:
    """``$XDG_CACHE_HOME/smacal/numba`` (an absolute XDG_CACHE_HOME only), else ~/.cache/..."""
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if os.path.isabs(xdg) else Path.home() / ".cache"
    return base / "smacal" / "numba"


def _writable_folder() -> str | None:
    """This environment's folder, created, probed as numba probes it, and described."""
    try:
        fields = environment()
        folder = cache_root() / environment_key(fields)
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
        described = folder / "environment.json"  # which environment a folder is, for a person
        if not described.exists():
            with tempfile.NamedTemporaryFile("w", dir=folder, delete=False) as out:
                json.dump(fields, out, indent=2, sort_keys=True)
            os.replace(out.name, described)
    except (OSError, RuntimeError):  # RuntimeError: Path.home() without a home
        return None
    return str(folder)


def _temporary_folder() -> str | None:
    try:
        folder = tempfile.mkdtemp(prefix="smacal-numba-")
    except OSError:
        return None
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    return folder


def configure() -> str | None:
    """Point numba's cache at this environment's folder (or a temporary one) and guard it.

    Returns the folder numba caches in, None when none could be made (numba's own fallbacks
    then apply, and the guard keeps a function without a cache folder from failing).
    """
    current = os.environ.get("NUMBA_CACHE_DIR", "")
    pid, _, ours = os.environ.get(MARK, "").partition(":")
    if current and current == ours and pid == str(os.getpid()):
        folder: str | None = current  # the other copy of this file configured this process
    elif current and current != ours:
        folder = current  # the user's choice
    else:
        folder = _writable_folder() or _temporary_folder()
        if folder is None:
            os.environ.pop("NUMBA_CACHE_DIR", None)
            os.environ.pop(MARK, None)
        else:
            os.environ["NUMBA_CACHE_DIR"] = folder
            os.environ[MARK] = f"{os.getpid()}:{folder}"
    if "numba" in sys.modules:  # imported before us: have it read the variable now
        from numba.core import config

        config.reload_config()
        _guard_or_warn()
    elif not any(getattr(f, "smacal_numba_guard", False) for f in sys.meta_path):
        sys.meta_path.insert(0, _GuardOnImport())
    return folder


def guard_numba_cache() -> None:
    """Make numba's cache loads, saves and cache set-up warn instead of raise (once per process).

    These are the methods numba's dispatcher calls (``Cache.load_overload``/``save_overload``,
    ``Dispatcher.enable_caching``); a failed load is a miss, so numba compiles the function.
    """
    from numba.core.caching import Cache
    from numba.core.dispatcher import Dispatcher
    from numba.core.errors import NumbaWarning

    if getattr(Cache.load_overload, "smacal_numba_guard", False):
        return
    reported: set[tuple[str, str, str]] = set()

    def report(what: str, where: object, error: Exception) -> None:
        key = (what, str(where), type(error).__name__)
        if key not in reported:  # a broken cache folder: one warning, not one per function
            reported.add(key)
            warnings.warn(
                f"numba could not {what} in {where} ({type(error).__name__}: {error}); "
                "the function is compiled in memory instead (further such errors there are "
                "not shown)",
                NumbaWarning,
                stacklevel=3,
            )

    def reset(cache: Any) -> None:
        try:
            cache.flush()  # an empty index: the next save writes a clean one
        except Exception:
            cache.disable()

    load, save, enable = Cache.load_overload, Cache.save_overload, Dispatcher.enable_caching

    def load_overload(self: Any, sig: Any, target_context: Any) -> Any:
        try:
            return load(self, sig, target_context)
        except Exception as error:
            report("load a function from its cache", self.cache_path, error)
            reset(self)
            return None

    def save_overload(self: Any, sig: Any, data: Any) -> None:
        try:
            save(self, sig, data)
        except Exception as error:
            report("save a function in its cache", self.cache_path, error)
            reset(self)

    def enable_caching(self: Any) -> None:
        try:
            enable(self)
        except Exception as error:  # RuntimeError "no locator available": no cache folder
            where = os.environ.get("NUMBA_CACHE_DIR") or "__pycache__ or the user cache"
            report("find a cache folder", where, error)

    for function in (load_overload, save_overload, enable_caching):
        function.smacal_numba_guard = True  # type: ignore[attr-defined]
    Cache.load_overload = load_overload  # type: ignore[method-assign]
    Cache.save_overload = save_overload  # type: ignore[method-assign]
    Dispatcher.enable_caching = enable_caching  # type: ignore[method-assign]


def _guard_or_warn() -> None:
    """guard_numba_cache(), but a numba without those methods loses the guard, not the run."""
    try:
        guard_numba_cache()
    except Exception as error:
        warnings.warn(
            f"numba's cache is not guarded ({type(error).__name__}: {error})", stacklevel=2
        )


class _GuardOnImport:
    """An import hook: guards numba's cache as soon as ``import numba`` has run.

    The guard needs numba's classes, and importing numba here would cost every import of
    ``models``, ``ingest`` or ``vision`` half a second, also where no kernel runs.
    """

    smacal_numba_guard = True

    def __init__(self) -> None:
        self._finding = False

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> Any:
        if name != "numba" or self._finding:
            return None
        self._finding = True
        try:
            spec = importlib.util.find_spec(name)  # numba's own spec, from the other finders
        finally:
            self._finding = False
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        run = spec.loader.exec_module

        def exec_module(module: Any) -> None:
            run(module)
            if self in sys.meta_path:
                sys.meta_path.remove(self)
            _guard_or_warn()

        spec.loader.exec_module = exec_module  # type: ignore[method-assign]  # this spec's only
        return spec
