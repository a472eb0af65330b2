"""bench/profile_stride.py: the perf map of numba's compiled functions.

The map is what lets ``perf report`` name JIT code; these tests check its
two parts without perf itself: the ELF symbol reader (against binutils'
``nm`` where it is installed) and the addresses (each must lie in this
process's executable memory)."""
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import locomotor as lm

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
import profile_stride  # noqa: E402


@pytest.fixture(scope="module")
def loaded():
    rm = lm.ReturnMap("slip", "apex-state")
    rm.iterate(np.array([1.0, 5.0]), 3)
    return rm


def test_symbol_reader_agrees_with_nm(loaded, tmp_path):
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("binutils' nm is not installed")
    blob = next(profile_stride.loaded_objects("locomotor_generated_engine"))
    obj = tmp_path / "engine.o"
    obj.write_bytes(blob)
    listed = subprocess.run([nm, "--defined-only", "-S", str(obj)], capture_output=True, text=True,
                            check=True).stdout
    # nm does not say which symbols are functions; every one of ours must be
    # among its text symbols, with its size
    text = {}
    for line in listed.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "TtWw":
            text[parts[3]] = int(parts[1], 16)
    ours = dict(profile_stride.elf_function_symbols(blob))
    assert ours, "no function symbols read"
    assert all(text.get(name) == size for name, size in ours.items())
    globals_ = {parts[3] for parts in (line.split() for line in listed.splitlines())
                if len(parts) == 4 and parts[2] in "TW"}
    assert globals_ <= set(ours)


def test_map_addresses_are_executable_code(loaded, tmp_path):
    path, count = profile_stride.write_perf_map(tmp_path / "perf.map")
    rows = [line.split(maxsplit=2) for line in path.read_text().splitlines()]
    assert count == len(rows) > 10
    spans = []
    for line in Path("/proc/self/maps").read_text().splitlines():
        fields = line.split()
        lo, hi = (int(v, 16) for v in fields[0].split("-"))
        if "x" in fields[1]:
            spans.append((lo, hi))
    names = []
    for start, size, name in rows:
        a, s = int(start, 16), int(size, 16)
        assert s > 0
        assert any(lo <= a < hi for lo, hi in spans), name
        names.append(profile_stride.short_name(name))
    assert "engine _run_core" in names
    assert any(n.startswith("model_slip ") or n.startswith("cfunc model_slip ") for n in names)


def test_not_elf_is_refused():
    with pytest.raises(ValueError):
        profile_stride.elf_function_symbols(b"\x80\x04not an object file")


@pytest.mark.parametrize("args", [["--seconds", "0"], ["--top", "0"]])
def test_bad_arguments_exit_2(args, capsys):
    assert profile_stride.main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and args[0] in err[0]
