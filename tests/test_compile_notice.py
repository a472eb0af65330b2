"""Whatever compiles says so on stderr (locomotor.engine.notice): one line
naming what compiles, that it happens once and where it is cached, then
"done in N s"; on a terminal and on a pipe alike, never on stdout, which
``--json`` keeps for its JSON; nothing when everything is cached."""
import json
import os
import pty
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTICE = re.compile(r"locomotor: compiling model 'rimless-wheel' \(once: the compiled code is cached in (\S+)\) \.\.\.")
DONE = re.compile(r"locomotor: done in \d+\.\d s")


def _env(cache_root: Path) -> dict:
    # the generic path: the model compiles in the process, in seconds
    return {**os.environ, "PYTHONPATH": str(ROOT), "LOCOMOTOR_CACHE_DIR": str(cache_root),
            "LOCOMOTOR_SPECIALISE": "0", "LOCOMOTOR_COMPILE_NOTICE": "1"}


CMD = [sys.executable, "-c", "import sys; from locomotor.cli import main; sys.exit(main())",
       "fixed-point", "rimless-wheel", "--json"]


def _on_pipe(cache_root: Path) -> tuple[str, str]:
    res = subprocess.run(CMD, env=_env(cache_root), capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    return res.stdout, res.stderr


def _on_terminal(cache_root: Path) -> tuple[str, str]:
    """stdout on a pipe, stderr on a pseudo-terminal (as a user's shell
    with ``> result.json``)."""
    main_fd, tty_fd = pty.openpty()
    proc = subprocess.Popen(CMD, env=_env(cache_root), stdout=subprocess.PIPE, stderr=tty_fd, text=True)
    os.close(tty_fd)
    chunks = []
    while True:
        try:
            data = os.read(main_fd, 4096)
        except OSError:  # EIO: the terminal's other side is closed
            break
        if not data:
            break
        chunks.append(data)
    out = proc.stdout.read()
    assert proc.wait(timeout=600) == 0
    os.close(main_fd)
    return out, b"".join(chunks).decode().replace("\r\n", "\n")


@pytest.mark.cold_compile
@pytest.mark.parametrize("stderr_is", ["pipe", "terminal"])
def test_a_cold_compile_says_what_once_where_and_how_long(engine_only_cache, stderr_is):
    run = _on_pipe if stderr_is == "pipe" else _on_terminal
    out, err = run(engine_only_cache)
    assert json.loads(out)["fixed_point"]  # stdout is the JSON alone
    lines = [line for line in err.splitlines() if line.startswith("locomotor:")]
    assert len(lines) == 2, err
    where = NOTICE.fullmatch(lines[0])
    assert where, lines[0]
    assert Path(where.group(1)) == next(engine_only_cache.glob("numba-*"))
    assert DONE.fullmatch(lines[1]), lines[1]
    # once: the next run finds everything cached and says nothing
    out_again, err_again = run(engine_only_cache)
    assert json.loads(out_again) == json.loads(out)
    assert "locomotor:" not in err_again


def test_a_compile_outside_the_generated_modules_is_named_by_its_function(capsys, monkeypatch):
    import numba

    from locomotor.engine import notice

    monkeypatch.setenv("LOCOMOTOR_COMPILE_NOTICE", "1")
    notice.install()

    @numba.njit
    def add_one(v):
        return v + 1

    assert add_one(1) == 2
    assert add_one(2) == 3  # compiled already: no second notice
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and "add_one" in err[0] and err[0].startswith("locomotor: compiling ")
    assert DONE.fullmatch(err[1])
    monkeypatch.setenv("LOCOMOTOR_COMPILE_NOTICE", "0")
    assert add_one(1.5) == 2.5  # a new signature compiles, silenced
    assert capsys.readouterr().err == ""
