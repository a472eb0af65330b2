"""Compile one generated module into the cache, in a process of its own.

``python -m locomotor.engine.background MODULE_FILE LOCK_FILE`` imports the
module (its cfuncs compile at import, ``cache=True`` writes them to numba's
cache), then removes the lock that the process which started it created
(:func:`locomotor.engine.codegen.compiled_module`'s tier).  It runs at a
lower priority, so that the run that started it, which goes on on the
generic path meanwhile, keeps the processor it needs.  A failure is written
beside the lock (``.failed``), so that later runs do not start it again and
stay on the generic path, which gives the same bits.
"""
from __future__ import annotations

import importlib.util
import os
import sys
import traceback
from pathlib import Path


def compile_module(path: Path) -> None:
    spec = importlib.util.spec_from_file_location(f"locomotor_generated_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)


def main(argv: list[str]) -> int:
    path, lock = Path(argv[0]), Path(argv[1])
    try:
        os.nice(10)
    except (AttributeError, OSError):
        pass
    try:
        compile_module(path)
        from . import cache  # after the compile: this process exists to compile, and starts lean

        cache.fix_modes(path.parent, path.stem)
        return 0
    except BaseException:
        try:
            cache_failed = lock.with_suffix(".failed")
            cache_failed.write_text(traceback.format_exc())
        except OSError:
            pass
        return 1
    finally:
        try:
            lock.unlink()
        except OSError:
            pass


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
