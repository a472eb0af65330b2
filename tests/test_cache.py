"""The compiled-code cache: shared read-only caches are used, unusable ones
bypassed with a warning naming them, damaged entries rebuilt once, files
written readable by others.

The cases run on a small generated module (two numba functions, one of them
compiled lazily as the engine's are, compiling in well under a second), not
on the engine.  The machine the suite runs on may run as root, which ignores
permission bits: the read-only cases then run in a child process that drops
to the unprivileged user ``nobody`` after importing numba (the interpreter
may live where that user cannot read); as another user they run with the
folders chmod-ed read-only.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import pytest

from locomotor.engine import cache, codegen

SOURCE = textwrap.dedent('''\
    from numba import cfunc, njit, types


    @njit(cache=True)
    def twice(v):
        return 2.0 * v


    @njit(cache=True)
    def thrice_later(v):
        return 3.0 * v


    @cfunc(types.float64(types.float64), cache=True)
    def model_twice_plus_one(v):
        return twice(v) + 1.0
    ''')

ROOT = os.geteuid() == 0 if hasattr(os, "geteuid") else False
NOBODY = 65534


def stem_of(source=SOURCE, name="tiny"):
    import hashlib

    digest = hashlib.sha256("\0".join([source, codegen._ENGINE_SOURCES, codegen.numba.__version__,
                                       sys.version]).encode()).hexdigest()[:20]
    return f"{name}_{digest}"


def fresh_load(folder, monkeypatch, source=SOURCE, name="tiny"):
    """Load as a new process would: nothing of the module kept in memory."""
    monkeypatch.setenv("LOCOMOTOR_CACHE_DIR", str(folder))
    monkeypatch.setattr(codegen, "_loaded", {})
    sys.modules.pop(f"locomotor_generated_{stem_of(source, name)}", None)
    return codegen._load(name, source)


def snapshot(folder):
    return {str(p.relative_to(folder)): (p.stat().st_mtime_ns, p.stat().st_size)
            for p in Path(folder).rglob("*") if p.is_file()}


@pytest.fixture(scope="module")
def filled(tmp_path_factory):
    """A cache folder holding the module with both functions compiled."""
    root = tmp_path_factory.mktemp("filled")
    with pytest.MonkeyPatch.context() as mp:
        mod = fresh_load(root, mp)
        assert mod.model_twice_plus_one.ctypes(2.0) == 5.0 and mod.thrice_later(2.0) == 6.0
    return root


@pytest.fixture
def copy_of(tmp_path):
    def make(src):
        dst = tmp_path / "cache"
        shutil.copytree(src, dst)
        return dst
    return make


def entry(folder):
    return Path(folder) / f"numba-{codegen.numba.__version__}"


def test_second_load_is_served_by_the_cache(filled, monkeypatch):
    before = snapshot(filled)
    mod = fresh_load(filled, monkeypatch)
    assert mod.model_twice_plus_one.cache_hits == 1
    assert mod.thrice_later(1.0) == 3.0 and mod.thrice_later.stats.cache_hits
    assert snapshot(filled) == before


def test_files_and_folders_are_readable_by_others(tmp_path, monkeypatch):
    old = os.umask(0o077)  # a private umask must not make a private cache
    try:
        mod = fresh_load(tmp_path / "new", monkeypatch)
        mod.thrice_later(1.0)
    finally:
        os.umask(old)
    mod = fresh_load(tmp_path / "new", monkeypatch)  # the lazily compiled files are fixed on the next load
    folder = entry(tmp_path / "new")
    for d in (tmp_path / "new", folder, folder / "__pycache__"):
        assert d.stat().st_mode & 0o777 == 0o755, d
    files = list(folder.rglob(f"{stem_of()}*"))
    assert len(files) >= 5
    for f in files:
        assert f.stat().st_mode & 0o777 == 0o644, f
    assert not list(folder.rglob("*.tmp*"))


@pytest.mark.parametrize("damage", ["empty module", "garbage index", "truncated object",
                                    "garbage index of a lazily compiled function"])
def test_damaged_entry_is_discarded_and_rebuilt_once(filled, copy_of, monkeypatch, damage):
    folder = copy_of(filled)
    pyc = entry(folder) / "__pycache__"
    stem = stem_of()
    if damage == "empty module":
        (entry(folder) / f"{stem}.py").write_text("")
    elif damage == "garbage index":
        next(pyc.glob(f"{stem}.model_twice_plus_one-*.nbi")).write_bytes(b"\x80\x04garbage")
    elif damage == "truncated object":
        f = next(pyc.glob(f"{stem}.model_twice_plus_one-*.nbc"))
        f.write_bytes(f.read_bytes()[:200])
    else:
        next(pyc.glob(f"{stem}.thrice_later-*.nbi")).write_bytes(b"not a pickle at all")
    mod = fresh_load(folder, monkeypatch)
    assert mod.model_twice_plus_one.ctypes(2.0) == 5.0
    assert mod.thrice_later(2.0) == 6.0
    assert mod.model_twice_plus_one.cache_hits == 0  # rebuilt, not read
    assert cache._damage(entry(folder), stem) is None
    again = fresh_load(folder, monkeypatch)  # and the rebuilt entry serves the next run
    assert again.model_twice_plus_one.cache_hits == 1


def test_damage_numba_trips_on_is_rebuilt_once(filled, copy_of, monkeypatch):
    # damage the check before import does not see (a well-formed pickle of
    # the wrong thing): numba's own failure triggers the one rebuild
    folder = copy_of(filled)
    import pickle

    f = next((entry(folder) / "__pycache__").glob(f"{stem_of()}.model_twice_plus_one-*.nbc"))
    f.write_bytes(pickle.dumps(("not", "compiled", "code")))
    mod = fresh_load(folder, monkeypatch)
    assert mod.model_twice_plus_one.ctypes(2.0) == 5.0 and mod.model_twice_plus_one.cache_hits == 0


def test_an_entry_that_fails_after_its_rebuild_names_its_path(tmp_path, monkeypatch):
    source = SOURCE + "\nraise OSError('device unreadable')\n"
    with pytest.raises(cache.CacheError) as info:
        fresh_load(tmp_path, monkeypatch, source=source, name="broken")
    msg = str(info.value)
    assert str(entry(tmp_path) / f"{stem_of(source, 'broken')}.py") in msg and "device unreadable" in msg
    assert "\n" not in msg


def test_folder_that_cannot_exist_is_bypassed_with_one_warning(tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(cache, "_warned", set())
    with pytest.warns(cache.CacheWarning) as record:
        mod = fresh_load(blocker / "cache", monkeypatch)
    assert mod.model_twice_plus_one.ctypes(1.0) == 3.0
    assert len(record) == 1
    msg = str(record[0].message)
    assert str(blocker / "cache") in msg and str(cache.private_root()) in msg and "\n" not in msg
    assert (cache.private_root() / f"numba-{codegen.numba.__version__}" / f"{stem_of()}.py").exists()


def test_private_fallback_of_another_user_is_refused(tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    cache.private_root().mkdir(mode=0o777)
    os.chmod(cache.private_root(), 0o777)  # anyone could have planted modules there
    with pytest.raises(cache.CacheError, match="writable by others"):
        fresh_load(blocker / "cache", monkeypatch)


# -- read-only caches, as a user who cannot write them ----------------------

CHILD = textwrap.dedent('''\
    import json, os, sys, tempfile, warnings
    from locomotor.engine import codegen
    args = json.loads(sys.argv[1])
    # compile once where we may, so that numba's compiler is imported before
    # dropping to a user who cannot read the interpreter's folder
    os.environ["LOCOMOTOR_CACHE_DIR"] = args["warm"]
    codegen._load("warm", "from numba import cfunc, types\\n@cfunc(types.float64(types.float64), cache=True)\\n"
                          "def model_w(v):\\n    return v\\n")
    if args["drop"]:
        os.setgid(65534)
        os.setuid(65534)
    tempfile.tempdir = args["tmp"]
    os.environ.pop("LOCOMOTOR_CACHE_DIR")
    if args["cache"]:
        os.environ["LOCOMOTOR_CACHE_DIR"] = args["cache"]
    os.environ["HOME"] = args["home"]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mod = codegen._load("tiny", args["source"])
        value = mod.model_twice_plus_one.ctypes(2.0) + mod.thrice_later(1.0)
    print(json.dumps({"value": value, "hits": mod.model_twice_plus_one.cache_hits,
                      "lazy_hits": sum(mod.thrice_later.stats.cache_hits.values()),
                      "warnings": [str(w.message) for w in caught]}))
    ''')


@pytest.fixture
def shared_tmp():
    """Folders under the system temporary folder, which ``nobody`` can reach
    (pytest's own are private to their user)."""
    made = []

    def make(mode=0o755):
        d = Path(tempfile.mkdtemp(prefix="locomotor-test-", dir="/tmp"))
        os.chmod(d, mode)
        made.append(d)
        return d
    yield make
    for d in made:
        for p in [d, *d.rglob("*")]:
            try:
                os.chmod(p, 0o755 if p.is_dir() else 0o644)
            except OSError:
                pass
        shutil.rmtree(d, ignore_errors=True)


def read_only(folder):
    for p in [folder, *folder.rglob("*")]:
        if p.is_dir():
            os.chmod(p, 0o555)


def run_as_other_user(shared_tmp, cache_folder=None, home="/nonexistent"):
    tmp = shared_tmp(0o777)
    args = {"drop": ROOT, "tmp": str(tmp), "cache": str(cache_folder) if cache_folder else None,
            "home": str(home), "warm": str(shared_tmp() / "warm"), "source": SOURCE}
    res = subprocess.run([sys.executable, "-c", CHILD, json.dumps(args)], capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["value"] == 8.0
    return out, tmp


def test_read_only_filled_cache_is_used_without_compiling(filled, shared_tmp):
    shared = shared_tmp()
    shutil.copytree(filled, shared / "cache")
    read_only(shared / "cache")
    if not ROOT and os.access(shared / "cache", os.W_OK):
        pytest.skip("chmod does not make folders read-only here")
    before = snapshot(shared / "cache")
    out, tmp = run_as_other_user(shared_tmp, shared / "cache")
    assert out["hits"] == 1 and out["lazy_hits"] == 1  # loaded, not compiled
    assert snapshot(shared / "cache") == before
    assert len(out["warnings"]) == 1 and str(shared / "cache") in out["warnings"][0]
    assert "reading its entries" in out["warnings"][0]


def test_empty_read_only_cache_is_bypassed(shared_tmp):
    shared = shared_tmp()
    (shared / "cache").mkdir()
    read_only(shared / "cache")
    if not ROOT and os.access(shared / "cache", os.W_OK):
        pytest.skip("chmod does not make folders read-only here")
    out, tmp = run_as_other_user(shared_tmp, shared / "cache")
    assert out["hits"] == 0
    assert len(out["warnings"]) == 1 and str(shared / "cache") in out["warnings"][0]
    assert list(Path(tmp).glob("locomotor-cache-*/numba-*/tiny_*.py"))


def test_read_only_home_is_bypassed(shared_tmp):
    home = shared_tmp()
    read_only(home)
    if not ROOT and os.access(home, os.W_OK):
        pytest.skip("chmod does not make folders read-only here")
    out, tmp = run_as_other_user(shared_tmp, None, home=home)
    assert len(out["warnings"]) == 1 and str(home / ".cache" / "locomotor") in out["warnings"][0]


@pytest.mark.skipif(not ROOT, reason="files owned by another user need root to make")
def test_cache_of_another_user_with_private_files_is_bypassed(filled, shared_tmp):
    # what the cache looked like when generated modules were written 0600
    shared = shared_tmp()
    shutil.copytree(filled, shared / "cache")
    for p in (shared / "cache").rglob("*"):
        if p.is_file():
            os.chmod(p, 0o600)
    out, tmp = run_as_other_user(shared_tmp, shared / "cache")
    assert out["hits"] == 0  # unreadable: compiled again, privately
    assert len(out["warnings"]) == 1 and str(shared / "cache") in out["warnings"][0]


# -- planted code: nothing found in a cache folder others can write runs ----

class Planted:
    """A pickle that creates ``marker`` when it is loaded."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def plant_index(folder, marker):
    """Replace an index of the entry by numba's version header followed by
    the payload, where numba keeps (stamp, overloads)."""
    import pickle

    index = next((entry(folder) / "__pycache__").glob(f"{stem_of()}.model_twice_plus_one-*.nbi"))
    index.write_bytes(pickle.dumps(codegen.numba.__version__) + pickle.dumps(Planted(marker)))
    return index


def test_damage_check_parses_and_does_not_unpickle(filled, copy_of, tmp_path):
    import pickle

    folder = copy_of(filled)
    marker = tmp_path / "ran"
    index = plant_index(folder, marker)
    assert cache._damage(entry(folder), stem_of()) is None  # well formed: left to numba, in a safe folder
    assert not marker.exists()
    index.write_bytes(pickle.dumps(Planted(marker)))  # a payload where the version string belongs
    assert "version string" in cache._damage(entry(folder), stem_of())
    assert not marker.exists()


@pytest.mark.parametrize("how", ["folder writable by others", "folder of another user", "entry of another user"])
def test_planted_index_is_not_run(filled, copy_of, tmp_path, monkeypatch, how):
    if how != "folder writable by others" and not ROOT:
        pytest.skip("files owned by another user need root to make")
    folder = copy_of(filled)
    marker = tmp_path / "ran"
    index = plant_index(folder, marker)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(cache, "_warned", set())
    if how == "folder writable by others":
        os.chmod(entry(folder) / "__pycache__", 0o777)
    elif how == "folder of another user":
        for p in [folder, *folder.rglob("*")]:
            os.chown(p, NOBODY, NOBODY)
    else:
        os.chown(index, NOBODY, NOBODY)
    with warnings_caught() as caught:
        mod = fresh_load(folder, monkeypatch)
        assert mod.model_twice_plus_one.ctypes(2.0) == 5.0 and mod.thrice_later(2.0) == 6.0
    assert not marker.exists()
    messages = [str(w.message) for w in caught if issubclass(w.category, cache.CacheWarning)]
    if how == "entry of another user":
        # our own folder: the foreign file is discarded, and the entry compiled again
        assert messages == [] and mod.model_twice_plus_one.cache_hits == 0
        assert index.stat().st_uid == os.getuid()
    else:
        assert len(messages) == 1 and "not safe" in messages[0] and str(entry(folder)) in messages[0]
        assert "compiling there" in messages[0]
        assert index.exists()  # a folder not ours is left alone


def warnings_caught():
    import warnings

    class Caught(warnings.catch_warnings):
        def __enter__(self):
            got = super().__enter__()
            warnings.simplefilter("always")
            return got
    return Caught(record=True)
