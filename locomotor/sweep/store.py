"""The zarr store of a sweep: a template written once, chunks written into
their regions, a ``done`` flag per point written last.

The template (coordinates, attributes, the metadata of every variable) is
written by ``to_zarr(compute=False)`` into a temporary folder that is then
renamed to the store, so a store either exists whole or not at all.  Each
chunk of points is one zarr chunk of every variable; its results are
written with ``to_zarr(region=...)`` and only then its ``done`` flags, so a
sweep killed at any moment leaves every chunk either complete (done) or to
be recomputed (its half-written data is overwritten with the same values).
A ``done`` chunk that cannot be read (killed while it was written) counts
as not done.
"""
from __future__ import annotations

import json
import os
import shutil
import warnings
from pathlib import Path

import numpy as np

from ..model import LocomotorRuntimeError, Model, ModelError
from .compute import BASIN_CODES, MAP_STATUSES, METRIC_ERRORS, OUTCOMES, SIM_OUTCOMES, VERDICTS, legend
from .spec import (
    chunk_grid, chunk_slices, n_chunks, shape_of, spec_difference, spec_json, variable_names,
)

SPEC_ATTR = "sweep_spec"
# called each time the store loads xarray: the viz layer, above this one,
# registers its notebook view of a sweep (ds.locomotor) here
XARRAY_HOOKS: list = []


def _xr():
    try:
        import xarray as xr  # the optional 'sweep' extra
    except ImportError:  # pragma: no cover - the sweep extra is missing
        raise ModelError("sweeps need xarray, zarr and dask: pip install 'locomotor[sweep]'") from None
    for hook in XARRAY_HOOKS:
        hook()
    return xr


def variable_layout(spec: dict) -> dict[str, tuple[tuple[str, ...], np.dtype, dict]]:
    """name -> (trailing dims, dtype, attrs) of every result variable."""
    out: dict[str, tuple[tuple[str, ...], np.dtype, dict]] = {}
    if spec["job"] == "basin":
        out.update({
            "label": ((), np.int8, {"long_name": "what the point's iterates did", **legend(BASIN_CODES)}),
            "returns": ((), np.int64, {"long_name": "returns to converge, to close the other orbit or to fail "
                                                    "(-1: undecided)"}),
            "period": ((), np.int64, {"long_name": "least period of the other orbit (0 elsewhere)"}),
            "status": ((), np.int64, {"long_name": "engine status of a failing point's last return "
                                                   "(-1: not a point of the section)"}),
        })
    elif spec["job"] == "viability":
        out["next_index"] = ((), np.int64, {"long_name": "flat grid index of the state nearest the image "
                                                         "(-1: the return fails, -2: the image leaves the grid)"})
    elif "coords" in spec:
        c = ", ".join(spec["coords"])
        out.update({
            "fixed_point": (("coordinate",), np.float64, {"long_name": f"fixed point ({c})",
                                                          "coordinate_names": list(spec["coords"])}),
            "jacobian": (("coordinate", "coordinate_in"), np.float64,
                         {"long_name": "central-difference Jacobian of the return map at the fixed point"}),
            "eigenvalues": (("eig",), np.complex128,
                            {"long_name": "eigenvalues of the Jacobian, largest modulus first"}),
            "max_modulus": ((), np.float64, {"long_name": "|lambda|max"}),
            "abs_det": ((), np.float64, {"long_name": "|det| of the Jacobian"}),
            "verdict": ((), np.int8, {"long_name": "linear stability", **legend(VERDICTS),
                                      "tolerance": spec["stability_tol"]}),
            "period": ((), np.float64, {"long_name": "time of one return", "units": "model time"}),
            "residual": ((), np.float64, {"long_name": "|R(z) - z| (max norm)"}),
            "iterations": ((), np.int32, {"long_name": "Newton iterations"}),
            "outcome": ((), np.int8, {"long_name": "outcome of the fixed-point search", **legend(OUTCOMES)}),
            "map_status": ((), np.int8, {"long_name": "why the failing return failed", **legend(MAP_STATUSES)}),
            "warm_start": ((), np.bool_, {"long_name": "started from a solved neighbour (else from the guess)"}),
        })
    if "simulate" in spec:
        out["sim_outcome"] = ((), np.int8, {"long_name": "outcome of the simulation", **legend(SIM_OUTCOMES)})
        out["sim_time"] = ((), np.float64, {"long_name": "end time of the simulation"})
        for name, fid in spec["simulate"]["metrics"].items():
            out[name] = ((), np.float64, {"long_name": f"metric {name}", "function": fid})
        for name in spec["simulate"]["metrics"]:
            out[f"{name}_error"] = ((), np.int8, {"long_name": f"why metric {name} is missing",
                                                  **legend(METRIC_ERRORS)})
    assert list(out) == variable_names(spec)
    return out


def _extra_sizes(spec: dict) -> dict[str, int]:
    d = len(spec.get("coords", ()))
    return {"coordinate": d, "coordinate_in": d, "eig": d}


def template(spec: dict, model: Model, version: str):
    """The sweep's dataset with lazy (dask) variables: written with
    compute=False it stores coordinates, attributes and metadata only."""
    xr = _xr()
    import dask.array as da  # the optional 'sweep' extra

    dims = tuple(d["name"] for d in spec["grid"])
    shape = shape_of(spec)
    extra = _extra_sizes(spec)
    data = {}
    for name, (trail, dtype, attrs) in variable_layout(spec).items():
        full = shape + tuple(extra[t] for t in trail)
        fill = {np.dtype(np.float64): np.nan, np.dtype(np.complex128): np.nan + 0j}.get(np.dtype(dtype), 0)
        # one dask block per variable, the zarr chunks given as its encoding: a
        # block per zarr chunk made dask's graph of a 10^6-point template cost
        # seconds, for a write of metadata only (compute=False)
        data[name] = xr.Variable(dims + trail, da.full(full, fill, chunks=full, dtype=dtype), attrs,
                                 encoding={"chunks": tuple(spec["chunks"]) + tuple(extra[t] for t in trail)})
    data["done"] = xr.Variable(dims, da.zeros(shape, chunks=shape, dtype=bool),
                               {"long_name": "point computed and stored"}, encoding={"chunks": tuple(spec["chunks"])})
    coords = {d["name"]: (d["name"], np.asarray(d["values"]), {"units": d["unit"], "kind": d["kind"]})
              for d in spec["grid"]}
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({
        "title": f"locomotor sweep of {model.name!r} ({spec['job']})",
        "model": model.name,
        "model_doc": (model.doc or "").strip().splitlines()[0] if model.doc else "",
        "parameter_defaults": {p.name: p.default for p in model.params},
        "parameter_units": {p.name: p.unit for p in model.params},
        "parameters": spec["params"],
        "job": spec["job"],
        "locomotor_version": version,
        SPEC_ATTR: spec_json(spec),
    })
    if "section" in spec:
        ds.attrs.update({"section": spec["section"], "section_constants": spec["fixed"],
                         "coordinate_names": list(spec["coords"])})
    return ds


def _quiet():
    ctx = warnings.catch_warnings()
    ctx.__enter__()
    warnings.filterwarnings("ignore", message=".*[Cc]onsolidated metadata.*")
    return ctx


def stored_spec(path: str | os.PathLike) -> dict:
    import zarr  # the optional 'sweep' extra

    try:
        group = zarr.open_group(str(path), mode="r")
        raw = group.attrs[SPEC_ATTR]
    except Exception:
        raise ModelError(f"store {os.fspath(path)!r} exists but is not a locomotor sweep store; "
                         "give another --store") from None
    return json.loads(raw)


def prepare(path: str | os.PathLike, spec: dict, model: Model, version: str) -> None:
    """Create the store from its template, or check that the existing one
    holds this very sweep."""
    path = Path(path)
    if path.exists():
        diff = spec_difference(stored_spec(path), spec)
        if diff is not None:
            raise ModelError(f"store {os.fspath(path)!r} holds a different sweep ({diff}); "
                             "use another store or delete this one")
        # zarr writes a chunk as NAME.<id>.partial and renames it: a run killed
        # in between leaves the .partial behind (the chunk itself is redone)
        for stale in path.rglob("*.partial"):
            stale.unlink(missing_ok=True)
        return
    for stale in path.parent.glob(f".{path.name}.template-*"):
        # left by a run killed while it made one; another sweep's, still running, is kept
        owner = stale.name.rsplit("-", 1)[-1]
        if owner == str(os.getpid()) or not _pid_alive(owner):
            shutil.rmtree(stale, ignore_errors=True)
    tmp = path.with_name(f".{path.name}.template-{os.getpid()}")
    ds = template(spec, model, version)
    ctx = _quiet()
    try:
        # safe_chunks: the single dask block spans many zarr chunks, and is never written
        ds.to_zarr(str(tmp), compute=False, mode="w-", consolidated=False, zarr_format=3, safe_chunks=False)
    finally:
        ctx.__exit__(None, None, None)
    try:
        os.replace(tmp, path)
    except OSError:
        shutil.rmtree(tmp, ignore_errors=True)
        if not path.exists():
            raise
        raise LocomotorRuntimeError(
            f"store {os.fspath(path)!r} was created by another sweep while this one prepared it: another "
            "sweep is writing that store; wait for it, or run this same sweep again to join it") from None


def _pid_alive(text: str) -> bool:
    try:
        os.kill(int(text), 0)
    except (ValueError, ProcessLookupError):
        return False
    except PermissionError:
        return True
    return True


def done_chunks(path: str | os.PathLike, spec: dict) -> set[int]:
    """Indices of the chunks whose every point is stored."""
    import zarr  # the optional 'sweep' extra

    arr = zarr.open_array(str(Path(path) / "done"), mode="r")
    done = set()
    try:
        flags = arr[...]
        whole = True
    except Exception:
        whole = False
    for index in range(n_chunks(spec)):
        sl = chunk_slices(spec, index)
        try:
            ok = bool(np.all(flags[sl])) if whole else bool(np.all(arr[sl]))
        except Exception:
            ok = False  # a chunk file cut short by a kill: recompute it
        if ok:
            done.add(index)
    return done


class ChunkWriter:
    """Writes the chunks of one sweep into its store: each variable's zarr
    array opened once, a chunk's results written straight into its zarr
    chunks (they align), then its done flags.  The bytes are those xarray's
    ``to_zarr(region=...)`` writes (the same arrays, codecs and native
    dtypes), at about a third of its cost per chunk: xarray opened and
    decoded every variable of the store for each chunk, in the process that
    the workers share the cores with."""

    def __init__(self, path: str | os.PathLike, spec: dict):
        import zarr  # the optional 'sweep' extra

        group = zarr.open_group(str(path), mode="r+")
        self.spec = spec
        self.layout = variable_layout(spec)
        self.arrays = {name: group[name] for name in self.layout}
        self.done = group["done"]

    def write(self, index: int, arrays: dict[str, np.ndarray]) -> None:
        sl = chunk_slices(self.spec, index)
        for name, (_, dtype, _) in self.layout.items():
            self.arrays[name][sl] = np.asarray(arrays[name], dtype=dtype)
        self.done[sl] = np.ones(tuple(s.stop - s.start for s in sl), dtype=bool)


def write_chunk(path: str | os.PathLike, spec: dict, index: int, arrays: dict[str, np.ndarray]) -> None:
    """The chunk's results into their region, then its done flags."""
    ChunkWriter(path, spec).write(index, arrays)


def labelled(ds):
    """``ds`` with labels on its extra dims: ``coordinate`` and
    ``coordinate_in`` by the section's coordinate names (so
    ``ds.fixed_point.sel(coordinate="y")`` works), ``eig`` by rank (0 the
    largest modulus).  Added on opening, so stores written before have them
    too."""
    names = list(ds.attrs.get("coordinate_names", []))
    labels = {}
    for dim in ("coordinate", "coordinate_in"):
        if dim in ds.dims and dim not in ds.coords and len(names) == ds.sizes[dim]:
            labels[dim] = (dim, np.array(names),
                           {"long_name": "section coordinate" + (" (column of the Jacobian)" if dim.endswith("_in")
                                                                  else "")})
    if "eig" in ds.dims and "eig" not in ds.coords:
        labels["eig"] = ("eig", np.arange(ds.sizes["eig"]), {"long_name": "eigenvalue rank, largest modulus first"})
    return ds.assign_coords(labels) if labels else ds


def in_memory(spec: dict, model: Model, version: str, results: dict[int, dict[str, np.ndarray]]):
    """The dataset of a sweep without a store (results kept in memory)."""
    xr = _xr()
    lazy = template(spec, model, version)
    # fresh arrays: dask would hand identical fills back as one shared array
    ds = xr.Dataset({name: xr.Variable(v.dims, np.full(v.shape, v.dtype.type(0) if v.dtype.kind in "bi"
                                                       else np.nan, dtype=v.dtype), v.attrs)
                     for name, v in lazy.data_vars.items()}, coords=lazy.coords, attrs=lazy.attrs)
    for index, arrays in results.items():
        sl = chunk_slices(spec, index)
        for name, arr in arrays.items():
            ds[name].values[sl] = arr
        ds["done"].values[sl] = True
    return labelled(ds)


def open_sweep(path: str | os.PathLike):
    """The dataset of a sweep store (lazy; complete or not).

    Parameters
    ----------
    path : str or os.PathLike
        The sweep's zarr folder.

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    ModelError
        ``path`` is not a sweep store.
    """
    xr = _xr()
    stored_spec(path)
    ctx = _quiet()
    try:
        return labelled(xr.open_zarr(str(path), consolidated=False))
    finally:
        ctx.__exit__(None, None, None)


class SweepPlane:
    """Two swept dims of a sweep dataset (``y`` None for one), the others
    fixed at ``select`` ({name: value}, the nearest grid value) or at their
    first value: what a heat map or a page of the sweep shows.  ``x``
    defaults to the last swept dim and ``y`` to the one before it."""

    def __init__(self, ds, x: str | None = None, y: str | None = None, select: dict | None = None):
        spec = json.loads(ds.attrs["sweep_spec"])
        self.grid = [d["name"] for d in spec["grid"]]
        self.units = {d["name"]: d.get("unit", "") for d in spec["grid"]}
        if len(self.grid) < 2 and (x is None or y is None):
            x, y = self.grid[0], None
        else:
            x = x or self.grid[-1]
            y = y if y is not None else next(g for g in reversed(self.grid) if g != x)
        for dim in (x, y):
            if dim is not None and dim not in self.grid:
                raise ModelError(f"dimension {dim!r} is not swept; swept: {', '.join(self.grid)}")
        select = dict(select or {})
        for name in select:
            if name not in self.grid:
                raise ModelError(f"select {name!r} is not swept; swept: {', '.join(self.grid)}")
        self.x, self.y = x, y
        self.index: dict[str, int] = {}       # the fixed dims' grid indices
        self.fixed: dict[str, float] = {}     # and values
        for dim in self.grid:
            if dim in (x, y):
                continue
            values = ds[dim].values
            i = int(np.argmin(np.abs(values - select[dim]))) if dim in select else 0
            self.index[dim] = i
            self.fixed[dim] = float(values[i])

    @property
    def order(self) -> list[str]:
        """The plane's dims as an array's leading axes: (y, x), or (x,)."""
        return [d for d in (self.y, self.x) if d is not None]

    def cut(self, da):
        """``da`` on the plane: the fixed dims taken out, (y, x) first."""
        da = da.isel({d: i for d, i in self.index.items() if d in da.dims})
        return da.transpose(*self.order, *[d for d in da.dims if d not in self.order])


__all__ = ["prepare", "done_chunks", "write_chunk", "ChunkWriter", "open_sweep", "template", "chunk_grid", "SweepPlane"]
