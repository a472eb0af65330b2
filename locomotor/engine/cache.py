"""The on-disk cache of generated modules and of numba's compiled code.

One *entry* is a generated module ``<stem>.py`` (its name hashes its
content) and the files numba keeps for it: ``<stem>.*.nbi`` (index),
``<stem>.*.nbc`` (object code) and Python's ``<stem>.*.pyc``, in numba's
cache folder for that module (``__pycache__`` next to it, or under
``NUMBA_CACHE_DIR`` when that is set).

What a user can rely on:

* a cache folder that can be read but not written (a shared image, another
  user's cache, a read-only HOME) is still used: the entry is copied into a
  private folder and loaded from there, without recompiling;
* a folder that cannot be used at all is bypassed with one warning naming
  it (:class:`CacheWarning`), for a private folder under the system's
  temporary folder, per user;
* an entry whose files are damaged (a truncated module, garbage in numba's
  index or object files) is detected before numba reads it, discarded and
  rebuilt once; an error that remains names the entry's path;
* files are written atomically (a temporary file, then a rename) with mode
  0644, folders created 0755, so that one user's cache can serve others;
* nothing found in a cache is executed or unpickled unless the folder and
  the file belong to this user or to root and cannot be written by group
  or others (numba unpickles its index and object files, Python imports
  the modules): a cache folder that fails this is bypassed with one
  warning, an entry file that fails it is discarded (or, in a read-only
  folder, not copied), and the check for damage parses numba's pickles
  without loading them.
"""
from __future__ import annotations

import io
import os
import pickletools
import shutil
import stat
import tempfile
import warnings
from pathlib import Path

import numba
from numba.core.caching import _CacheLocator

from ..model import LocomotorRuntimeError

__all__ = ["CacheError", "CacheWarning", "FILE_MODE", "DIR_MODE", "private_root", "writable_folder",
           "prepare_entry", "discard_entry", "entry_files", "numba_cache_path", "fix_modes"]

FILE_MODE = 0o644
DIR_MODE = 0o755

_warned: set[str] = set()


class CacheError(LocomotorRuntimeError):
    """The compiled-code cache cannot be used, even after a rebuild."""


class CacheWarning(UserWarning):
    """A cache folder was bypassed (it is named in the message)."""


def private_root() -> Path:
    """This user's fallback cache folder under the temporary folder."""
    uid = os.getuid() if hasattr(os, "getuid") else os.environ.get("USERNAME", "user")
    return Path(tempfile.gettempdir()) / f"locomotor-cache-{uid}"


def _warn_once(message: str) -> None:
    if message not in _warned:
        _warned.add(message)
        # explicit, with no source line to quote: the warning prints as one line
        warnings.warn_explicit(message, CacheWarning, "locomotor", 0)


def _make_dirs(folder: Path, mode: int) -> None:
    """Create ``folder`` and missing parents with ``mode`` whatever the umask."""
    missing = []
    p = folder
    while not p.exists():
        missing.append(p)
        if p.parent == p:
            break
        p = p.parent
    for d in reversed(missing):
        try:
            d.mkdir(mode=mode)
        except FileExistsError:
            continue
        os.chmod(d, mode)


def _is_writable(folder: Path) -> bool:
    """Whether files can be created in ``folder`` (tried, not guessed from
    mode bits, which root ignores)."""
    try:
        _make_dirs(folder, DIR_MODE)
        tempfile.TemporaryFile(dir=folder).close()
        return True
    except OSError:
        return False


def _private_is_safe(root: Path) -> bool:
    """A private folder in a shared temporary folder must be ours and closed
    to others: modules imported from it are executed."""
    st = root.stat()
    return (not hasattr(os, "getuid") or st.st_uid == os.getuid()) and not st.st_mode & 0o022


def _untrusted(path: Path) -> str | None:
    """Why what ``path`` holds must not be executed (None: it may be): it
    belongs to a user other than this one and root, or group or others may
    write it.  A path that does not exist holds nothing."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return None
    except OSError as exc:
        return f"{path}: {exc.strerror or exc}"
    if hasattr(os, "getuid") and st.st_uid not in (0, os.getuid()):
        return f"{path} belongs to user {st.st_uid}"
    if st.st_mode & 0o022:
        return f"{path} can be written by others (mode {stat.S_IMODE(st.st_mode):o})"
    return None


def _untrusted_folder(folder: Path) -> str | None:
    """Why the cache folder ``folder`` must not be used: checked are the
    folder, the one it is in (which could swap it) and numba's folder for
    its entries with its parent."""
    numba_folder = numba_cache_path(folder / "entry.py")
    for p in dict.fromkeys([folder.parent, folder, numba_folder.parent, numba_folder]):
        reason = _untrusted(p)
        if reason:
            return reason
    return None


def _untrusted_files(folder: Path, stem: str) -> str | None:
    for f in entry_files(folder, stem):
        reason = _untrusted(f)
        if reason:
            return reason
    return None


def writable_folder(preferred: Path) -> tuple[Path, Path | None]:
    """(folder to write in, read-only folder to copy entries from or None).

    ``preferred`` when it is writable and safe (:func:`_untrusted_folder`);
    else this user's private folder, with ``preferred`` as the source of
    entries when it can be read and is safe, and one warning naming
    ``preferred``."""
    unsafe = None
    if _is_writable(preferred) and _is_writable(numba_cache_path(preferred / "entry.py")):
        unsafe = _untrusted_folder(preferred)
        if unsafe is None:
            return preferred, None
    root = private_root()
    private = root / preferred.name
    try:
        _make_dirs(root, 0o700)
        if not _private_is_safe(root):
            raise CacheError(f"the fallback cache folder {root} belongs to another user or is writable by "
                             "others; remove it or set LOCOMOTOR_CACHE_DIR to a folder of your own")
    except OSError as exc:
        raise CacheError(f"the cache folder {preferred} cannot be written and the fallback {root} cannot "
                         f"be created ({exc}); set LOCOMOTOR_CACHE_DIR to a writable folder") from None
    if not _is_writable(private):
        raise CacheError(f"neither the cache folder {preferred} nor the fallback {private} can be written; "
                         "set LOCOMOTOR_CACHE_DIR to a writable folder")
    if unsafe is None:
        unsafe = _untrusted_folder(preferred)
    try:
        readable = unsafe is None and preferred.is_dir() and os.access(preferred, os.R_OK | os.X_OK)
    except OSError:
        readable = False
    how = "reading its entries and compiling the rest" if readable else "compiling there"
    why = f"is not safe to use ({unsafe})" if unsafe else "cannot be written"
    _warn_once(f"the compiled-code cache {preferred} {why}; using {private} "
               f"({how}; set LOCOMOTOR_CACHE_DIR to choose)")
    return private, (preferred if readable else None)


def numba_cache_path(module_file: Path) -> Path:
    """The folder numba caches a module's functions in (its first locators:
    ``NUMBA_CACHE_DIR``, else ``__pycache__`` next to the module)."""
    if numba.config.CACHE_DIR:
        return Path(numba.config.CACHE_DIR) / _CacheLocator.get_suitable_cache_subpath(str(module_file))
    return module_file.parent / "__pycache__"


def entry_files(folder: Path, stem: str) -> list[Path]:
    """The files of the entry ``stem``: the module, then numba's and Python's."""
    cache = numba_cache_path(folder / f"{stem}.py")
    found = sorted(cache.glob(f"{stem}.*")) if cache.is_dir() else []
    return [folder / f"{stem}.py"] + [f for f in found if ".tmp." not in f.name]


def _replace_atomic(path: Path, fill) -> None:
    """Make ``path`` through a temporary file beside it that ``fill(fd, tmp)``
    writes, then a rename, mode 0644; nothing is left behind on failure."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        fill(fd, tmp)
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename, mode 0644."""
    def fill(fd, tmp):
        with os.fdopen(fd, "w") as fh:
            fh.write(text)

    _replace_atomic(path, fill)


def discard_entry(folder: Path, stem: str) -> None:
    """Delete every file of the entry ``stem`` (the module included)."""
    for f in entry_files(folder, stem):
        try:
            f.unlink()
        except FileNotFoundError:
            pass


def _copy_atomic(src: Path, dst: Path) -> None:
    def fill(fd, tmp):
        os.close(fd)
        shutil.copyfile(src, tmp)

    _replace_atomic(dst, fill)


def _copy_entry(source_folder: Path, folder: Path, stem: str, text: str) -> None:
    """Copy a read-only folder's intact entry ``stem`` into ``folder``."""
    src_module = source_folder / f"{stem}.py"
    try:
        if (_untrusted_files(source_folder, stem) or src_module.read_text() != text
                or _damage(source_folder, stem)):
            return
    except OSError:
        return
    dst_cache = numba_cache_path(folder / f"{stem}.py")
    _make_dirs(dst_cache, DIR_MODE)
    for f in entry_files(source_folder, stem)[1:]:
        try:
            _copy_atomic(f, dst_cache / f.name)
        except OSError:
            pass  # a file we cannot read is compiled again
    write_atomic(folder / f"{stem}.py", text)


_VERSION_OPCODES = {"PROTO", "FRAME", "SHORT_BINUNICODE", "BINUNICODE", "UNICODE", "MEMOIZE", "BINPUT",
                    "PUT", "STOP"}


def _walk_pickle(fh) -> list:
    """The opcodes of one pickle stream read from ``fh``, parsed and not
    executed (a pickle from anyone can run code when loaded)."""
    return [(op.name, arg) for op, arg, _ in pickletools.genops(fh)]


def _damage(folder: Path, stem: str) -> str | None:
    """What is wrong with numba's files of ``stem`` (None: nothing found).

    Parses them as numba writes them (``numba.core.caching.IndexDataCacheFile``),
    without unpickling: an index is a pickled version string, then one
    complete pickle stream (stamp, overloads); each object file one complete
    pickle stream.  Indexes of other numba versions are ignored by numba,
    and here.  A well-formed pickle of the wrong thing is left to numba,
    whose failure rebuilds the entry once (:func:`codegen._load`)."""
    for f in entry_files(folder, stem)[1:]:
        try:
            if f.suffix == ".nbi":
                with open(f, "rb") as fh:
                    header = _walk_pickle(fh)
                    rest = fh.read()
                if any(name not in _VERSION_OPCODES for name, _ in header):
                    return f"{f}: the index does not start with a version string"
                version = next((arg for name, arg in header if isinstance(arg, str)), None)
                if version != numba.__version__:
                    continue
                # a data file it names may be missing (numba writes the
                # index first): numba then compiles again, no damage
                _walk_pickle(io.BytesIO(rest))
            elif f.suffix == ".nbc":
                with open(f, "rb") as fh:
                    _walk_pickle(fh)
        except Exception as exc:  # any failure to parse is damage
            return f"{f}: {type(exc).__name__}: {exc}"
    return None


def prepare_entry(preferred: Path, stem: str, text: str) -> Path:
    """The module file of entry ``stem`` with content ``text``, ready to
    import: in ``preferred`` or the fallback folder, copied from a read-only
    ``preferred`` when it holds the entry, damaged files discarded."""
    folder, source = writable_folder(preferred)
    path = folder / f"{stem}.py"
    try:
        current = path.read_text() if path.exists() else None
    except (OSError, UnicodeDecodeError):
        current = None
    if current is None and source is not None:
        _copy_entry(source, folder, stem, text)
        current = path.read_text() if path.exists() else None
    if current != text or _untrusted_files(folder, stem) or _damage(folder, stem):
        discard_entry(folder, stem)
        write_atomic(path, text)
    _make_dirs(numba_cache_path(path), DIR_MODE)
    fix_modes(folder, stem)
    return path


def fix_modes(folder: Path, stem: str) -> None:
    """Give this user's files of the entry mode 0644 (numba creates them
    with the umask), so that others can read a shared cache."""
    for f in entry_files(folder, stem):
        try:
            st = f.stat()
            if (not hasattr(os, "getuid") or st.st_uid == os.getuid()) and st.st_mode & 0o777 != FILE_MODE:
                os.chmod(f, FILE_MODE)
        except OSError:
            pass
