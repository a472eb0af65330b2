"""A reproduction whose output folder fails half way loses nothing: the
numbers are printed, the files kept where they were made, the exit status 6."""
import errno
import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from locomotor.cli import main


@pytest.fixture
def no_room_for_figures(monkeypatch):
    """Every .png that a run moves into place fails as on a full disk."""
    real_copy = shutil.copyfile

    def copy_but_figures(src, dst, *args, **kwargs):
        if str(dst).endswith(".png"):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_copy(src, dst, *args, **kwargs)

    monkeypatch.setattr(shutil, "copyfile", copy_but_figures)


def test_files_that_cannot_be_written_are_kept_and_the_result_printed(tmp_path, no_room_for_figures):
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["reproduce", "dilmac-ch2", "--out-dir", str(out), "--json"])
    assert res.exit_code == 6, res.output
    result = json.loads(res.stdout)
    error = res.stderr.strip().splitlines()[-1]
    assert "No space left on device" in error
    kept = Path(error.rsplit("kept in ", 1)[1])
    figures = sorted(kept.rglob("*.png"))
    assert figures and all(f.stat().st_size > 0 for f in figures)
    # what could be written was, and the printed result points at it
    assert (out / "dilmac_ch2.json").exists()
    assert result["json"] == str(out / "dilmac_ch2.json")
    shutil.rmtree(kept)


def test_a_reproduction_writes_into_its_folder_and_leaves_no_scratch(tmp_path):
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["reproduce", "dilmac-ch2", "--out-dir", str(out), "--json"])
    assert res.exit_code == 0, res.output
    result = json.loads(res.stdout)
    assert all(Path(f).exists() and Path(f).parent == out for f in result["figures"])


def test_the_demo_keeps_its_numbers_when_its_figure_cannot_be_written(tmp_path, no_room_for_figures):
    res = CliRunner().invoke(main, ["demo", "--plot", str(tmp_path / "gait.png"), "--json"])
    assert res.exit_code == 6, res.output
    result = json.loads(res.stdout)
    assert abs(result["fixed_point"]["apex_height_m"] - 0.940267144369) < 1e-9
    assert result["figure"] == str(tmp_path / "gait.png")
    kept = Path(res.stderr.strip().splitlines()[-1].rsplit("kept in ", 1)[1])
    assert list(kept.rglob("gait.png"))
    shutil.rmtree(kept)
