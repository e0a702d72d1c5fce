"""Numba's on-disk cache (calib/numba_cache.py): one folder per environment, never a failed run.

Every run is a fresh interpreter in a subprocess with HOME and XDG_CACHE_HOME under tmp_path, so
no test reads or writes the user's cache. Environment B is a second interpreter environment over
the same tree: a venv made with --without-pip whose site-packages sees this venv's packages
through a .pth line (not its editable install: the tree is found from the working folder).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

import pytest
from smacal_testing import REPO

from calib import numba_cache

MARK = numba_cache.MARK

# The isobaric seed experiment on a coarse grid; prints where numba cached and what it loaded.
SIMULATE = """
import json, sys
import calib  # the application sets up the cache before models import numba
import numba, numpy as np
from models.parameters import ParameterSet
from models.registry import get_device
device = get_device("isobaric")
seed = device.seed_experiment()
setup = device.setup(seed.geometry, seed.ambient_c)
sim = device.simulate(ParameterSet.from_specs(device.parameters), seed.inputs,
                      np.linspace(0.0, seed.t_end, 200), setup=setup)
jitted = {id(v): v for n, m in list(sys.modules.items()) if n.startswith("models.")
          for v in vars(m).values() if isinstance(v, numba.core.dispatcher.Dispatcher)}
print(json.dumps({
    "models": sys.modules["models"].__file__, "prefix": sys.prefix,
    "cache_dir": numba.config.CACHE_DIR, "value": float(sim["strain"][-1]),
    "hits": sum(sum(d.stats.cache_hits.values()) for d in jitted.values()),
    "misses": sum(sum(d.stats.cache_misses.values()) for d in jitted.values()),
}))
"""

# Two small kernels; ``apply`` takes a jitted function as an argument (issue 11's pattern).
KERNELS = """
from numba import njit

@njit(cache=True)
def twice(x):
    return 2.0 * x

@njit(cache=True)
def apply(f, x):
    return f(x) + 1.0
"""
PROBE = """
import json, sys
{first}
import numba, probe_kernels as k
print(json.dumps({{
    "cache_dir": numba.config.CACHE_DIR, "value": k.apply(k.twice, 3.0),
    "hits": sum(k.twice.stats.cache_hits.values()),  # apply's key changes with each process
    "misses": sum(k.twice.stats.cache_misses.values()),
    "models": "models" in sys.modules, "ingest": "ingest" in sys.modules,
    "guarded": getattr(numba.core.caching.Cache.load_overload, "smacal_numba_guard", False),
}}))
"""


def clean_env(tmp_path: Path, **extra: str) -> dict[str, str]:
    """This process's environment without numba's or this module's settings, homes in tmp_path."""
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith("NUMBA_") and k not in (MARK, "PYTHONPATH")
    }
    env.update({"HOME": str(tmp_path / "home"), "XDG_CACHE_HOME": str(tmp_path / "xdg"), **extra})
    return env


def run(python: str | Path, code: str, cwd: Path, env: dict[str, str]) -> dict:
    done = subprocess.run(
        [str(python), "-c", code], cwd=cwd, env=env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.strip().splitlines()[-1])
    result["stderr"] = done.stderr
    return result


def snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    return {
        str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def compiled_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.suffix in (".nbi", ".nbc"))


@pytest.fixture
def kernels(tmp_path: Path) -> Path:
    """A working folder with the small kernels' module."""
    work = tmp_path / "work"
    work.mkdir()
    (work / "probe_kernels.py").write_text(KERNELS)
    return work


def probe(work: Path, env: dict[str, str], first: str = "import calib") -> dict:
    return run(sys.executable, PROBE.format(first=first), work, {**env, "PYTHONPATH": str(REPO)})


def test_the_key_is_stable_in_an_environment_and_changes_with_each_field() -> None:
    fields = numba_cache.environment()
    key = numba_cache.environment_key(fields)
    assert numba_cache.environment_key() == key
    again = subprocess.run(
        [sys.executable, "-c", "from calib import numba_cache as c; print(c.environment_key())"],
        cwd=REPO, capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert again.stdout.strip() == key  # the same in another process (no salted hash)
    for name in fields:
        changed = {**fields, name: fields[name] + "-other"}
        assert numba_cache.environment_key(changed) != key, name


@pytest.fixture
def environment_b(tmp_path: Path) -> Path:
    """A second interpreter environment (a venv without pip) that sees this venv's packages."""
    venv = tmp_path / "venv-b"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    purelib = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True, text=True, check=True,
    ).stdout.strip()  # fmt: skip
    ours = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (Path(purelib) / "environment_a.pth").write_text("\n".join(sorted(ours)) + "\n")
    return python


def test_two_environments_sharing_one_tree_each_use_their_own_cache(
    tmp_path: Path, environment_b: Path
) -> None:
    tree = tmp_path / "tree"  # the source tree both environments run
    for package in ("calib", "models"):  # calib/__init__ imports only its numba_cache
        shutil.copytree(
            REPO / package, tree / package, ignore=shutil.ignore_patterns("__pycache__")
        )
    env = clean_env(tmp_path)
    first_a = run(sys.executable, SIMULATE, tree, env)
    then_b = run(environment_b, SIMULATE, tree, env)
    folder_b = Path(then_b["cache_dir"])
    before = snapshot(folder_b)
    again_a = run(sys.executable, SIMULATE, tree, env)

    for result in (first_a, then_b, again_a):
        assert Path(result["models"]).is_relative_to(tree)
        assert result["value"] == first_a["value"]
        assert "Warning" not in result["stderr"], result["stderr"]
    folder_a = Path(first_a["cache_dir"])
    assert again_a["cache_dir"] == str(folder_a)
    assert folder_a != folder_b
    assert {folder_a.parent, folder_b.parent} == {tmp_path / "xdg" / "smacal" / "numba"}
    for folder, result in ((folder_a, first_a), (folder_b, then_b)):
        described = json.loads((folder / "environment.json").read_text())
        assert described["prefix"] == os.path.realpath(result["prefix"])
        assert any(p.name.startswith("isobaric.") for p in compiled_files(folder))
    assert first_a["misses"] > 0 and first_a["hits"] == 0
    assert then_b["misses"] > 0 and then_b["hits"] == 0  # B did not read A's entries
    assert again_a["hits"] > 0 and again_a["misses"] == 0  # A's second run compiles nothing
    assert snapshot(folder_b) == before  # A's runs leave B's folder alone
    assert compiled_files(tree) == []  # nothing is cached in the source tree


@pytest.mark.parametrize("broken", ["index", "data"])
def test_a_corrupted_cache_is_a_warning_and_is_rewritten(
    tmp_path: Path, kernels: Path, broken: str
) -> None:
    env = clean_env(tmp_path)
    warm = probe(kernels, env)
    files = compiled_files(Path(warm["cache_dir"]))
    suffix = ".nbi" if broken == "index" else ".nbc"
    assert any(p.suffix == suffix for p in files)
    for path in files:
        if path.suffix == suffix:
            path.write_bytes(b"\x80\x04garbage" + path.read_bytes()[: path.stat().st_size // 3])
    corrupted = probe(kernels, env)
    assert corrupted["value"] == warm["value"] == 7.0
    assert "could not load a function from its cache" in corrupted["stderr"]
    healed = probe(kernels, env)
    assert healed["misses"] == 0 and healed["hits"] > 0
    assert "Warning" not in healed["stderr"], healed["stderr"]


def test_a_failing_save_of_an_index_holding_jitted_arguments_is_a_warning(
    tmp_path: Path, kernels: Path
) -> None:
    """Issue 11: loading an index whose keys hold jitted functions from earlier processes
    rebuilds them, kept alive only by numba's last NUMBA_FUNCTION_CACHE_SIZE rebuilt functions
    (128; 1 here so three runs are enough); saving the index again then raises ReferenceError."""
    env = {**clean_env(tmp_path), "NUMBA_FUNCTION_CACHE_SIZE": "1"}
    bare = {**env, "NUMBA_CACHE_DIR": str(tmp_path / "bare")}  # numba without the guard
    plain = "import json"
    probe(kernels, bare, first=plain)
    probe(kernels, bare, first=plain)
    failing = subprocess.run(
        [sys.executable, "-c", PROBE.format(first=plain)],
        cwd=kernels, env=bare, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert failing.returncode != 0 and "ReferenceError" in failing.stderr  # what the guard is for

    results = [probe(kernels, env) for _ in range(3)]
    assert [r["value"] for r in results] == [7.0, 7.0, 7.0]
    assert "could not save a function in its cache" in results[2]["stderr"]
    assert "ReferenceError" in results[2]["stderr"]


def test_an_unwritable_cache_folder_falls_back_to_a_temporary_one(
    tmp_path: Path, kernels: Path
) -> None:
    blocker = tmp_path / "a-file"  # a file where the folder should go: unwritable even for root
    blocker.write_text("")
    env = clean_env(tmp_path, XDG_CACHE_HOME=str(blocker), HOME=str(blocker))
    result = probe(kernels, env)
    assert result["value"] == 7.0 and result["guarded"]
    folder = Path(result["cache_dir"])
    assert folder.parent == Path(tempfile.gettempdir()) and folder.name.startswith("smacal-numba-")
    assert not folder.exists()  # removed at exit
    assert compiled_files(kernels) == []


def test_no_cache_folder_anywhere_compiles_in_memory(tmp_path: Path, kernels: Path) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    (kernels / "__pycache__").write_text("")  # numba's in-tree fallback is blocked too
    env = clean_env(tmp_path, XDG_CACHE_HOME=str(blocker), HOME=str(blocker),
                    NUMBA_CACHE_DIR=str(blocker / "cache"))  # fmt: skip
    result = probe(kernels, env)  # without the guard: RuntimeError "no locator available"
    assert result["value"] == 7.0 and result["hits"] == 0
    assert "could not find a cache folder" in result["stderr"]


def test_the_users_numba_cache_dir_is_kept_and_an_inherited_one_is_not(
    tmp_path: Path, kernels: Path
) -> None:
    own = tmp_path / "own"
    result = probe(kernels, clean_env(tmp_path, NUMBA_CACHE_DIR=str(own)))
    assert result["cache_dir"] == str(own) and compiled_files(own)
    # set by smacal in a parent process (say, of another environment): recomputed here
    inherited = clean_env(tmp_path, NUMBA_CACHE_DIR=str(own), **{MARK: f"1:{own}"})
    result = probe(kernels, inherited)
    assert Path(result["cache_dir"]).parent == tmp_path / "xdg" / "smacal" / "numba"


def test_calib_sets_up_the_cache_without_importing_models_or_ingest(
    tmp_path: Path, kernels: Path
) -> None:
    result = probe(kernels, clean_env(tmp_path), first="import calib")
    assert not result["ingest"] and not result["models"] and result["guarded"]
    assert Path(result["cache_dir"]).parent == tmp_path / "xdg" / "smacal" / "numba"
