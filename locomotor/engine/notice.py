"""Whatever compiles says so on stderr: one line before (what compiles,
that it happens once, where the result is cached), one after ("done in
N s").

numba reports a compile, and only a compile (a function loaded from its
cache is not one), as the event ``numba:compile``; a listener on it sees
every compile, whichever call caused it.  A compile outside any
:func:`announce` block is named by its function (the engine's entry points
compile on their first call); inside one, the block's description names
all of them and the pair of lines is printed once, around the block.  The
lines go to stderr whether or not it is a terminal (a user waiting on a
pipe or in CI waits as long), never to stdout, which ``--json`` keeps for
its JSON.  ``LOCOMOTOR_COMPILE_NOTICE=0`` silences them.
"""
from __future__ import annotations

import contextlib
import os
import sys
import time

from numba.core import event

__all__ = ["announce", "install", "describe_module", "say"]

_blocks: list[dict] = []  # the announce() blocks open now, innermost last
_depth = 0  # nesting of numba:compile events now in progress
_started = 0.0


# where the compiled code is cached: codegen (which imports this module)
# says so at install, so that the notice can name the folder
_cache_location = None


def _cache_folder() -> str:
    return str(_cache_location()) if _cache_location is not None else "the locomotor cache"


def enabled() -> bool:
    """False when ``LOCOMOTOR_COMPILE_NOTICE=0`` (the test suite's setting:
    its tests read what the commands write, and a cold cache is not theirs
    to report)."""
    return os.environ.get("LOCOMOTOR_COMPILE_NOTICE", "1").strip().lower() not in ("0", "false", "no", "off")


def say(text: str) -> None:
    """One line ``locomotor: text`` on stderr."""
    if not enabled():
        return
    try:
        print(f"locomotor: {text}", file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass  # a closed stderr must not break the run


def _start_line(what: str) -> str:
    return f"compiling {what} (once: the compiled code is cached in {_cache_folder()}) ..."


def describe_module(module_name: str) -> str:
    """What the generated module ``module_name`` is, in words."""
    stem = module_name.removeprefix("locomotor_generated_")
    if stem.startswith("engine_"):
        return "the engine"
    return f"model {stem.removeprefix('model_').rsplit('_', 1)[0]!r}"


def _function_what(data) -> str:
    try:
        fn = data["dispatcher"].py_func
    except Exception:  # a dispatcher without a Python function
        return "numba code"
    if fn.__module__.startswith("locomotor_generated_"):
        return f"{describe_module(fn.__module__)}'s {fn.__name__}"
    return f"{fn.__module__}.{fn.__qualname__}"


class _Listener(event.Listener):
    def on_start(self, ev):
        global _depth, _started
        _depth += 1
        if _depth != 1:
            return
        block = _blocks[-1] if _blocks else None
        if block is None:
            _started = time.perf_counter()
            say(_start_line(_function_what(ev.data)))
        elif not block["said"]:
            block["said"] = True
            block["t0"] = time.perf_counter()
            say(_start_line(block["what"]))

    def on_end(self, ev):
        global _depth
        _depth -= 1
        if _depth == 0 and not _blocks:
            say(f"done in {time.perf_counter() - _started:.1f} s")


_listener = _Listener()
_installed = False


def install(cache_location=None) -> None:
    """Listen to numba's compiles (once per process); ``cache_location()``
    gives the folder the notice names."""
    global _installed, _cache_location
    if cache_location is not None:
        _cache_location = cache_location
    if not _installed:
        event.register("numba:compile", _listener)
        _installed = True


@contextlib.contextmanager
def announce(what: str):
    """Compiles inside the block are announced once, as ``what``."""
    install()
    block = {"what": what, "said": False, "t0": 0.0}
    _blocks.append(block)
    try:
        yield block
    finally:
        _blocks.pop()
        if block["said"]:
            say(f"done in {time.perf_counter() - block['t0']:.1f} s")
