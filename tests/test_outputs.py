"""One output-path rule for every command that writes a file: through a
symbolic link to its target, a device node or FIFO refused (exit 6, the
result kept in a temporary file named on stderr) and left as it was,
"wrote X" only for a write that happened, a figure at exactly the path given.

Device nodes and FIFOs are made in a temporary folder (mknod needs root;
those cases are skipped otherwise): no system file is touched."""
import os
import re
import stat
from pathlib import Path

import pytest
from click.testing import CliRunner

import locomotor as lm
from locomotor.cli import EXIT_WRITE, main

ROOT = os.geteuid() == 0 if hasattr(os, "geteuid") else False
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "s.zarr"
    lm.sweep("slip", {"alpha": [68.0, 70.0], "k": [15000.0, 16000.0]}, guess={"y": 0.94}, executor="serial",
             store=str(path), progress=False)
    return str(path)


def commands(store):
    """Every command that writes a file: (name, arguments with the output as OUT, kind of file)."""
    return {
        "simulate --out": (["simulate", "slip", "--crossings", "1", "--out", "OUT"], "text"),
        "simulate --plot": (["simulate", "slip", "--crossings", "1", "--plot", "OUT"], "png"),
        "report": (["report", "rimless-wheel", "--returns", "2", "--crossings", "1", "--out", "OUT"], "text"),
        "report-sweep": (["report-sweep", store, "--out", "OUT"], "text"),
        "plot-sweep": (["plot-sweep", store, "--out", "OUT"], "png"),
        "continue --plot": (["continue", "rimless-wheel", "gamma", "--from", "0.08", "--to", "0.09",
                             "--max-points", "3", "--plot", "OUT"], "png"),
        "continue --html": (["continue", "rimless-wheel", "gamma", "--from", "0.08", "--to", "0.09",
                             "--max-points", "3", "--html", "OUT"], "text"),
        "demo --plot": (["demo", "--plot", "OUT"], "png"),
        "reproduce --html": (["reproduce", "slip-seyfarth", "--out-dir", "OUTDIR", "--html", "OUT"], "text"),
        "animate --out": (["animate", "rimless-wheel", "--t-end", "0.2", "--fps", "5", "--out", "OUT"], "text"),
    }


CASES = list(commands("STORE"))


def invoke(store, case, out, tmp_path):
    args, kind = commands(store)[case]
    args = [str(out) if a == "OUT" else str(tmp_path / "outdir") if a == "OUTDIR" else a for a in args]
    if case == "animate --out" and not str(out).endswith(".html"):
        pass
    return CliRunner().invoke(main, args), kind


def output_name(case):
    return "page.html" if case == "animate --out" else "target"


def kept_file(res):
    found = re.search(r"kept the output in (\S+)", res.output)
    if found:
        return Path(found.group(1))
    found = re.search(r"they are kept in (\S+)", res.output)  # a reproduced result's files
    return next(Path(found.group(1)).rglob("figure*")) if found else None


@pytest.mark.parametrize("case", CASES)
def test_symlink_is_written_through(store, tmp_path, case):
    target = tmp_path / output_name(case)
    target.write_text("old")
    link = tmp_path / ("link.html" if case == "animate --out" else "link")
    link.symlink_to(target)
    res, kind = invoke(store, case, link, tmp_path)
    assert res.exit_code in (0, 4), res.output
    assert link.is_symlink() and os.readlink(link) == str(target)
    data = target.read_bytes()
    assert data != b"old"
    if kind == "png":
        assert data.startswith(PNG)  # the figure is there, not at target.png
        assert not Path(str(target) + ".png").exists() and not Path(str(link) + ".png").exists()
    assert f"wrote {link}" in res.output
    assert not [p for p in tmp_path.iterdir() if ".tmp" in p.name]


@pytest.mark.skipif(not ROOT, reason="mknod of a character device needs root")
@pytest.mark.parametrize("case", CASES)
def test_device_node_is_refused_and_kept(store, tmp_path, case):
    # a private copy of /dev/full's device numbers (1, 7), made here: writes to it fail with ENOSPC
    node = tmp_path / ("full.html" if case == "animate --out" else "full")
    os.mknod(node, 0o666 | stat.S_IFCHR, os.makedev(1, 7))
    link = tmp_path / ("to-full.html" if case == "animate --out" else "to-full")
    link.symlink_to(node)
    for path in (node, link):
        res, kind = invoke(store, case, path, tmp_path)
        assert res.exit_code == EXIT_WRITE, res.output
        assert f"wrote {path}" not in res.output
        assert "not a regular file" in res.output
        assert stat.S_ISCHR(os.stat(node).st_mode) and os.stat(node).st_rdev == os.makedev(1, 7)
        kept = kept_file(res)
        assert kept is not None and kept.stat().st_size > 0, res.output
        if kind == "png":
            assert kept.read_bytes().startswith(PNG)
        kept.unlink()
        assert "Traceback" not in res.output
    if case == "demo --plot":
        assert f"not written: {path}" in res.output


@pytest.mark.parametrize("case", ["simulate --out", "report", "plot-sweep"])
def test_fifo_is_refused_without_blocking(store, tmp_path, case):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    res, _ = invoke(store, case, fifo, tmp_path)  # opening a FIFO to check it would wait for a reader
    assert res.exit_code == EXIT_WRITE, res.output
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and "not a regular file" in res.output
    kept_file(res).unlink()


def test_figure_without_suffix_is_written_as_png_to_that_path(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    from locomotor.plots import save

    fig, _ = plt.subplots()
    path = tmp_path / "figure"
    assert save(fig, path) == str(path)
    assert path.read_bytes().startswith(PNG) and list(tmp_path.iterdir()) == [path]


def test_write_page_refuses_a_folder_and_keeps_a_files_mode(tmp_path):
    from locomotor.report import write_page

    with pytest.raises(OSError, match="a folder"):
        write_page("<p>", tmp_path)
    page = tmp_path / "p.html"
    page.write_text("old")
    os.chmod(page, 0o600)
    write_page("<p>new</p>", page)
    assert page.read_text() == "<p>new</p>" and stat.S_IMODE(page.stat().st_mode) == 0o600
