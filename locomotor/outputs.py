"""The one rule for every file locomotor writes (pages, figures, CSV,
animations, reproduced results), from the API and the command line alike.

* A path that is a symbolic link is written through, to its target (the
  link stays a link).
* The target must be a regular file or not exist yet: anything else (a
  device node such as ``/dev/full``, a FIFO, a socket, a folder) is refused
  with an ``OSError`` naming it, and left as it is.
* The content is written to a temporary file beside the target and renamed
  onto it, so an existing file is never left half-written and nothing is
  claimed written unless the rename happened; on failure the temporary file
  is removed.
* A figure goes to exactly the path given: its format is the path's suffix
  (PNG when it has none), and no suffix is appended.
"""
from __future__ import annotations

import errno
import os
import shutil
import stat
import tempfile
from pathlib import Path

__all__ = ["NotARegularFile", "output_target", "write_file", "write_text", "copy_file", "save_figure", "figure_format"]

NEW_FILE_MODE = 0o644


class NotARegularFile(OSError):
    """An output path that exists and is not a regular file (a device, a FIFO, a folder)."""


def output_target(path) -> Path:
    """The file that writing ``path`` writes: the end of its symbolic links.
    An ``OSError`` when it exists and is not a regular file.

    Parameters
    ----------
    path : str or os.PathLike
        The path to be written.

    Returns
    -------
    pathlib.Path
        The resolved target.

    Raises
    ------
    NotARegularFile
        The path exists and is a folder, a device or a FIFO.
    """
    target = Path(os.path.realpath(path))
    try:
        st = os.stat(target)
    except FileNotFoundError:
        return target
    if not stat.S_ISREG(st.st_mode):
        kind = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file"
        raise NotARegularFile(errno.EEXIST, f"{kind}; allowed: a regular file or a new path", str(path))
    return target


def write_file(path, write) -> Path:
    """Make ``path`` (:func:`output_target`) by ``write(tmp)``, which writes
    a temporary file with the same suffix beside the target, then a rename.
    An existing file keeps its permission bits; a new one gets 0644.

    Parameters
    ----------
    path : str or os.PathLike
        The file to make.
    write : callable
        ``write(tmp)`` writes the content to the temporary file ``tmp``.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    NotARegularFile
        The path exists and is not a regular file.
    """
    target = output_target(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        mode = NEW_FILE_MODE
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".tmp{target.suffix}", dir=target.parent)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, mode)
        # checked again at the last moment: a FIFO or device made meanwhile is not replaced
        output_target(path)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return Path(path)


def write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` by :func:`write_file`'s rule.

    Parameters
    ----------
    path : str or os.PathLike
        The file to make.
    text : str
        Its content.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    def fill(tmp):
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
    return write_file(path, fill)


def copy_file(source, path) -> Path:
    """Copy the file ``source`` to ``path`` by :func:`write_file`'s rule.

    Parameters
    ----------
    source : str or os.PathLike
        The file copied.
    path : str or os.PathLike
        The file to make.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return write_file(path, lambda tmp: shutil.copyfile(source, tmp))


def figure_format(fig, path) -> str:
    """The path's suffix when matplotlib writes that format, else PNG.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to be written.
    path : str or os.PathLike
        The file name.

    Returns
    -------
    str
        A matplotlib format name (``"png"``, ``"svg"``, ``"pdf"``, ...).
    """
    suffix = Path(path).suffix.lower().lstrip(".")
    return suffix if suffix in fig.canvas.get_supported_filetypes() else "png"


def save_figure(fig, path, dpi: int = 110) -> Path:
    """Write ``fig`` to exactly ``path`` (not closing it).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or os.PathLike
        The file; its suffix gives the format.
    dpi : int, optional
        Resolution of a raster format.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    fmt = figure_format(fig, path)
    return write_file(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format=fmt))
