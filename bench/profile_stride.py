"""Where a SLIP stride's time goes, function by function, with Linux perf.

Run with ``.venv/bin/python bench/profile_stride.py [--closed-form]
[--seconds S] [--top N] [--data FILE]``.  It warms the stride up, writes a
perf map of numba's compiled functions for this process
(``/tmp/perf-<pid>.map``, which ``perf report`` reads for code that has no
symbols of its own), runs ``perf record`` on itself while the compiled loop
iterates, and prints each function's share of the samples.  Needs ``perf``
(the ``linux-perf`` package) and ``kernel.perf_event_paranoid`` <= 2; a
virtual machine without hardware counters samples the CPU clock.

numba's JIT code is loaded from its cache as ELF object files, which LLVM
links into anonymous memory: perf sees addresses, not names.  Where the
object files keep the names (the ``.nbc`` files of each generated module
in locomotor's cache), LLVM's execution engine gives each one's address in
this process; a function that several objects define (numba links every
callee into each caller's library) has one address, the one the engine
resolved.  To annotate a function's instructions, disassemble the object
that defines it (``objdump -d --disassemble=NAME``) and line perf's
offsets up with it (``perf script -F ip,sym,symoff``).

Profiles are shares of one run; compare shares of two builds, or convert
them with each build's stride time from the same alternating rounds
(``make bench``), not times across runs.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import baselines  # noqa: E402

_STT_FUNC = 2
_SHT_SYMTAB = 2


def elf_function_symbols(blob: bytes) -> list[tuple[str, int]]:
    """(name, size) of every defined function symbol of a little-endian
    ELF64 object file (numba's object code on x86-64 and aarch64)."""
    if blob[:4] != b"\x7fELF" or blob[4] != 2 or blob[5] != 1:
        raise ValueError("not a little-endian ELF64 object")
    shoff, = struct.unpack_from("<Q", blob, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", blob, 0x3A)
    sections = [struct.unpack_from("<IIQQQQIIQQ", blob, shoff + i * shentsize) for i in range(shnum)]
    out = []
    for _name, kind, _flags, _addr, offset, size, link, _info, _align, entsize in sections:
        if kind != _SHT_SYMTAB:
            continue
        strtab_offset = sections[link][4]
        for j in range(size // entsize):
            st_name, st_info, _other, st_shndx, _value, st_size = struct.unpack_from(
                "<IBBHQQ", blob, offset + j * entsize)
            if st_info & 0xF != _STT_FUNC or st_shndx == 0 or st_name == 0:
                continue
            end = blob.index(b"\0", strtab_offset + st_name)
            out.append((blob[strtab_offset + st_name:end].decode(), st_size))
    return out


def _object_files(nbc: Path) -> list[bytes]:
    """The ELF objects inside one of numba's ``.nbc`` cache files (a pickle
    that holds each library's object code as bytes)."""
    raw = nbc.read_bytes()
    out = []
    start = raw.find(b"\x7fELF")
    while start >= 0:
        out.append(raw[start:])
        start = raw.find(b"\x7fELF", start + 1)
    return out


def loaded_objects(prefix: str = "locomotor_generated_"):
    """The ELF objects in numba's cache of every loaded generated module
    whose name starts with ``prefix`` (the engine's and each model's)."""
    from locomotor.engine.cache import numba_cache_path

    for name, module in list(sys.modules.items()):
        path = getattr(module, "__file__", None)
        if not name.startswith(prefix) or not path:
            continue
        path = Path(path)
        for nbc in sorted(numba_cache_path(path).glob(f"{path.stem}.*.nbc")):
            yield from _object_files(nbc)


def jit_functions() -> dict[str, int]:
    """name -> size of every function in the object code of the generated
    modules this process has loaded."""
    found: dict[str, int] = {}
    for blob in loaded_objects():
        try:
            symbols = elf_function_symbols(blob)
        except (ValueError, struct.error, IndexError):
            continue
        for symbol, size in symbols:
            found[symbol] = max(size, found.get(symbol, 0))
    return found


def write_perf_map(path: str | os.PathLike | None = None) -> tuple[Path, int]:
    """Write ``start size name`` for every loaded JIT function to ``path``
    (default ``/tmp/perf-<pid>.map``); returns the path and the count."""
    from numba.core.registry import cpu_target

    engine = cpu_target.target_context.codegen()._engine._ee
    rows = set()
    for symbol, size in jit_functions().items():
        address = engine.get_function_address(symbol)
        if address and size:
            rows.add((address, size, symbol))
    path = Path(path or f"/tmp/perf-{os.getpid()}.map")
    path.write_text("".join(f"{a:x} {s:x} {n}\n" for a, s, n in sorted(rows)))
    return path, len(rows)


def short_name(symbol: str) -> str:
    """A numba-mangled name cut to its module's kind and function name
    (``engine _run_core``, ``model_slip _step_mode1``)."""
    m = re.match(r"^(cfunc\.)?_ZN(?:\d+locomotor_generated_)?(?:\d+)?(.*?)B\d+v\d+", symbol)
    if not m:
        return symbol[:100]
    body = m.group(2)
    parts = re.match(r"([a-z_]+?)_[0-9a-f]{20}(\d+)(.*)", body)
    if parts:
        body = f"{parts.group(1)} {parts.group(3)}"
    else:
        body = re.sub(r"\d+", ".", body).strip(".")
    return ("cfunc " if m.group(1) else "") + body


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--closed-form", action="store_true", help="closed-form flight (default: integrated)")
    ap.add_argument("--seconds", type=float, default=15.0, help="how long perf samples (default 15)")
    ap.add_argument("--top", type=int, default=25, help="how many functions to print (default 25)")
    ap.add_argument("--data", default=None, help="perf.data to keep (default: a temporary file)")
    args = ap.parse_args(argv)
    if not args.seconds > 0:
        print(f"--seconds must be > 0, got {args.seconds}", file=sys.stderr)
        return 2
    if not args.top >= 1:
        print(f"--top must be >= 1, got {args.top}", file=sys.stderr)
        return 2
    perf = shutil.which("perf")
    if perf is None:
        print("perf is not installed (Debian: apt install linux-perf)", file=sys.stderr)
        return 2

    import locomotor as lm
    from locomotor.models.slip import slip

    start = np.array([baselines.APEX_START["y"], baselines.APEX_START["vx"]])
    model = "slip" if args.closed_form else slip("integrated")
    rm = lm.ReturnMap(model, "apex-state")
    rm.iterate(start, 100)
    map_path, count = write_perf_map()
    if args.data:
        data = args.data
    else:
        fd, data = tempfile.mkstemp(suffix=".perf.data")
        os.close(fd)
    record = subprocess.Popen([perf, "record", "-F", "4000", "-p", str(os.getpid()), "-o", data,
                               "--", "sleep", str(args.seconds)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    done = threading.Event()
    strides = 0

    def wait():
        record.wait()
        done.set()

    threading.Thread(target=wait, daemon=True).start()
    time.sleep(0.5)
    while not done.is_set():
        rm.iterate(start, 2000)
        strides += 2000
    if record.returncode != 0:
        print(f"perf record failed: {record.stderr.read().strip().splitlines()[-1:]}", file=sys.stderr)
        return 1
    report = subprocess.run([perf, "report", "-i", data, "--no-children", "--sort", "sym", "--stdio"],
                            capture_output=True, text=True).stdout
    flight = "closed-form" if args.closed_form else "integrated"
    print(f"SLIP stride, {flight} flight: {strides} strides sampled over {args.seconds:g} s; "
          f"{count} JIT functions mapped ({map_path})")
    shown = 0
    for line in report.splitlines():
        m = re.match(r"\s*([\d.]+)%\s+\[[.k]\]\s+(\S+)", line)
        if not m:
            continue
        print(f"  {float(m.group(1)):6.2f} %  {short_name(m.group(2))}")
        shown += 1
        if shown >= args.top:
            break
    if args.data is None:
        os.unlink(data)
    map_path.unlink(missing_ok=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
