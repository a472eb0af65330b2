"""Benchmark: how long a user waits for the first result, cache empty.

Run with ``make bench-compile`` (or ``.venv/bin/python bench/bench_compile.py``).
For each model, ``locomotor fixed-point MODEL --json`` runs in a new
process with ``LOCOMOTOR_CACHE_DIR`` pointing to a fresh folder, three ways:

* **engine cold**: the folder empty, so the engine and the model compile;
* **engine warm**: the folder holds the compiled engine and nothing of the
  model (a copy of the engine-cold folder with the model's entries taken
  out, modification times kept, which numba's cache checks);
* **warm**: the same folder again once everything is compiled, the time
  every later run takes.

Each figure is the wall time and the CPU time (user + system) of that
process.  Where a tier compiles a model's own stages in a background
process (``locomotor.engine.codegen``), the first result does not wait for
it; the bench does, before the warm run, and prints that process's time as
``background``.  The same runs are made on the previous main
(``--base``, default ``/work/wt-base`` when it exists) in the same run,
alternately, so that the two sets see the same load: on a shared machine
times across runs are not comparable, times within one run are.

Options: ``--models slip,rhex`` (default: slip, simplest-walker, rhex,
steinkamp-hopper), ``--engine-cold first|all`` (which models also run
with the engine cold; default all; the engine's compile is minutes on a
loaded machine, ``first`` pays it once per tree), ``--no-base``,
``--base PATH``, ``--json`` (one JSON line at the end).
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
DEFAULT_MODELS = ("slip", "simplest-walker", "rhex", "steinkamp-hopper")
DEFAULT_BASE = Path("/work/wt-base")


def _numba_folder(cache_root: Path) -> Path:
    import numba

    return cache_root / f"numba-{numba.__version__}"


def run_first_result(tree: Path, model: str, cache_root: Path) -> dict:
    """``locomotor fixed-point MODEL --json`` from source tree ``tree``
    with the cache in ``cache_root``: wall and CPU seconds, the fixed point."""
    env = dict(os.environ, LOCOMOTOR_CACHE_DIR=str(cache_root), PYTHONPATH=str(tree))
    env.pop("LOCOMOTOR_SPECIALISE", None)  # what a user gets
    cmd = [sys.executable, "-c", "import sys; from locomotor.cli import main; sys.exit(main())",
           "fixed-point", model, "--json"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=tree)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        raise SystemExit(f"bench_compile: {' '.join(cmd[3:])} failed in {tree} (exit {proc.returncode}):\n"
                         f"{proc.stderr[-2000:]}")
    result = json.loads(proc.stdout)
    return {"wall_s": wall, "cpu_s": cpu, "fixed_point": result.get("fixed_point"),
            "notice": [line for line in proc.stderr.splitlines() if "compil" in line]}


def wait_for_background(cache_root: Path, limit_s: float = 3600.0) -> float:
    """Wait until no background compile holds a lock in the cache (the
    tiered engine's ``*.compiling`` files); the seconds waited."""
    folder = _numba_folder(cache_root)
    t0 = time.perf_counter()
    while any(folder.glob("*.compiling")) and time.perf_counter() - t0 < limit_s:
        time.sleep(0.5)
    return time.perf_counter() - t0


def engine_only_copy(source: Path, dest: Path) -> None:
    """``source``'s cache without any model's entries (modification times
    kept: numba's index checks the module file's stamp)."""
    shutil.copytree(source, dest, copy_function=shutil.copy2)
    folder = _numba_folder(dest)
    for f in list(folder.glob("model_*")) + list((folder / "__pycache__").glob("model_*")):
        f.unlink()


def bench_model(label: str, tree: Path, model: str, engine_cold: bool, work: Path, log) -> dict:
    """One model's runs on one tree: engine cold (when asked, and always for
    the tree's first model, whose folder gives the engine-only copy), engine
    warm, warm."""
    row = {}
    engine_cache = work / f"{label}-engine"
    if engine_cold or not engine_cache.exists():
        cold = work / f"{label}-{model}-cold"
        row["engine_cold"] = run_first_result(tree, model, cold)
        row["engine_cold"]["background_s"] = wait_for_background(cold)
        log(label, model, "engine cold", row["engine_cold"])
        if not engine_cache.exists():
            engine_only_copy(cold, engine_cache)
        shutil.rmtree(cold)
    warm_engine = work / f"{label}-{model}-engine-warm"
    engine_only_copy(engine_cache, warm_engine)
    row["engine_warm"] = run_first_result(tree, model, warm_engine)
    row["engine_warm"]["background_s"] = wait_for_background(warm_engine)
    log(label, model, "engine warm", row["engine_warm"])
    row["warm"] = run_first_result(tree, model, warm_engine)
    log(label, model, "warm", row["warm"])
    shutil.rmtree(warm_engine)
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--models", default=",".join(DEFAULT_MODELS))
    ap.add_argument("--engine-cold", choices=("first", "all"), default="all")
    ap.add_argument("--base", type=Path, default=DEFAULT_BASE if DEFAULT_BASE.is_dir() else None)
    ap.add_argument("--no-base", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    models = [m for m in args.models.split(",") if m]
    from locomotor.models import model_names

    unknown = [m for m in models if m not in model_names()]
    if unknown:
        print(f"--models: unknown model {unknown[0]!r}; allowed: {', '.join(model_names())}", file=sys.stderr)
        return 2
    trees = [("this", ROOT)]
    if args.base is not None and not args.no_base:
        if not (args.base / "locomotor" / "__init__.py").is_file():
            print(f"--base: {args.base} is not a locomotor source tree", file=sys.stderr)
            return 2
        trees.append(("base", args.base.resolve()))

    def log(label, model, kind, r):
        extra = f", background {r['background_s']:.1f} s more" if r.get("background_s", 0) > 0.5 else ""
        print(f"  {label:4s} {model:18s} {kind:12s} {r['wall_s']:7.1f} s wall {r['cpu_s']:7.1f} s CPU{extra}",
              flush=True)

    print(f"first result of `locomotor fixed-point MODEL` (new process, empty cache): {', '.join(models)}",
          flush=True)
    results = {label: {} for label, _ in trees}
    with tempfile.TemporaryDirectory(prefix="bench-compile-") as tmp:
        # the trees alternate model by model, so that a burst of load hits both
        for i, model in enumerate(models):
            for label, tree in trees:
                cold = args.engine_cold == "all" or i == 0
                results[label][model] = bench_model(label, tree, model, cold, Path(tmp), log)
    print()
    print(f"{'model':18s} {'':4s} {'engine cold':>13s} {'engine warm':>13s} {'warm':>13s}   (wall s / CPU s)")
    for model in models:
        for label, _ in trees:
            row = results[label][model]

            def cell(kind):
                r = row.get(kind)
                return f"{r['wall_s']:5.1f}/{r['cpu_s']:5.1f}" if r else "-"

            print(f"{model:18s} {label:4s} {cell('engine_cold'):>13s} {cell('engine_warm'):>13s} "
                  f"{cell('warm'):>13s}")
        if len(trees) == 2:
            same = results["this"][model]["warm"]["fixed_point"] == results["base"][model]["warm"]["fixed_point"]
            print(f"{'':18s} the same fixed point, digit for digit, as the previous main: {same}")
    if args.json:
        print(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
