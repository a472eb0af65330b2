"""Calls from compiled code into a model's C callbacks, by address.

Each model's functions are wrapped in ``numba.cfunc`` callbacks with the
pointer signatures below (:mod:`locomotor.engine.codegen`); the engine gets
their addresses as plain int64 values and calls through these intrinsics, so
neither side embeds the other and both stay in numba's on-disk cache.

Array arguments are passed as pointers to their data; the callbacks wrap
them again with ``numba.carray``.
"""
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from .layout import CALLBACK_ORDER

_DBL = ir.DoubleType()
_I64 = ir.IntType(64)
_PTR = _DBL.as_pointer()
_IR = {"i": _I64, "f": _DBL, "a": _PTR}
_RET = {"v": ir.VoidType(), "f": _DBL, "i": _I64}


def _caller(ret: str, kinds: str):
    """Code generator calling ``addr(*args)``; kinds: i int64, f float64, a array."""

    def codegen(context, builder, signature, args):
        addr, rest = args[0], args[1:]
        values = []
        for kind, ty, v in zip(kinds, signature.args[1:], rest):
            values.append(context.make_array(ty)(context, builder, v).data if kind == "a" else v)
        fnty = ir.FunctionType(_RET[ret], [_IR[k] for k in kinds])
        result = builder.call(builder.inttoptr(addr, fnty.as_pointer()), values)
        return context.get_dummy_value() if ret == "v" else result

    return codegen


_RET_TYPE = {"v": types.void, "f": types.float64, "i": types.int64}


def _sig(ret, *args):
    return _RET_TYPE[ret](*args)


@intrinsic
def call_flow(typingctx, addr, mode, t, x, p, dx):
    return _sig("v", addr, mode, t, x, p, dx), _caller("v", "ifaaa")


@intrinsic
def call_threshold(typingctx, addr, mode, k, x, xe, tau, p):
    return _sig("f", addr, mode, k, x, xe, tau, p), _caller("f", "iiaafa")


@intrinsic
def call_when(typingctx, addr, mode, k, x, xe, tau, p):
    return _sig("i", addr, mode, k, x, xe, tau, p), _caller("i", "iiaafa")


@intrinsic
def call_reset(typingctx, addr, mode, k, x, p, xn):
    return _sig("v", addr, mode, k, x, p, xn), _caller("v", "iiaaa")


@intrinsic
def call_closed_form(typingctx, addr, mode, tau, xe, p, x):
    return _sig("v", addr, mode, tau, xe, p, x), _caller("v", "ifaaa")


@intrinsic
def call_closed_form_step(typingctx, addr, mode, xe, p):
    return _sig("f", addr, mode, xe, p), _caller("f", "iaa")


@intrinsic
def call_lift(typingctx, addr, sec, z, p, s, x):
    return _sig("i", addr, sec, z, p, s, x), _caller("i", "iaaaa")


@intrinsic
def call_reduce(typingctx, addr, sec, x, p, s, z):
    return _sig("v", addr, sec, x, p, s, z), _caller("v", "iaaaa")


@intrinsic
def call_step(typingctx, addr, mode, t, h, W, ncols, p, atol, rtol):
    return _sig("f", addr, mode, t, h, W, ncols, p, atol, rtol), _caller("f", "iffaiaff")


@intrinsic
def call_scan(typingctx, addr, mode, t, h, t_entry, W, ncols, p, n_samples, zero_start):
    return _sig("i", addr, mode, t, h, t_entry, W, ncols, p, n_samples, zero_start), _caller("i", "ifffaiaii")


@intrinsic
def call_cfscan(typingctx, addr, mode, t, t_new, t_entry, W, ncols, p, n_samples, zero_start):
    return _sig("i", addr, mode, t, t_new, t_entry, W, ncols, p, n_samples, zero_start), _caller("i", "ifffaiaii")


@intrinsic
def call_dense(typingctx, addr, mode, t, h, W, ncols, p):
    return _sig("v", addr, mode, t, h, W, ncols, p), _caller("v", "iffaia")


@intrinsic
def call_dense_threshold(typingctx, addr, mode, k, tq, t, h, t_entry, W, ncols, p):
    return _sig("f", addr, mode, k, tq, t, h, t_entry, W, ncols, p), _caller("f", "iiffffaia")


@intrinsic
def call_dense_sample(typingctx, addr, mode, t, h, t_entry, W, ncols, p, n_samples):
    return _sig("v", addr, mode, t, h, t_entry, W, ncols, p, n_samples), _caller("v", "ifffaiai")


# C signatures of the callbacks, for numba.cfunc in the generated modules
_P = types.CPointer(types.float64)
_SIGNATURES = {
    "flow": types.void(types.int64, types.float64, _P, _P, _P),
    "threshold": types.float64(types.int64, types.int64, _P, _P, types.float64, _P),
    "when": types.int64(types.int64, types.int64, _P, _P, types.float64, _P),
    "reset": types.void(types.int64, types.int64, _P, _P, _P),
    "closed_form": types.void(types.int64, types.float64, _P, _P, _P),
    "closed_form_step": types.float64(types.int64, _P, _P),
    "lift": types.int64(types.int64, _P, _P, _P, _P),
    "reduce": types.void(types.int64, _P, _P, _P, _P),
    # the model's own DOP853 step and threshold pre-scan (specialised.py);
    # W is passed as its data pointer and column count
    "step": types.float64(types.int64, types.float64, types.float64, _P, types.int64, _P,
                          types.float64, types.float64),
    "scan": types.int64(types.int64, types.float64, types.float64, types.float64, _P, types.int64,
                        _P, types.int64, types.int64),
    "cfscan": types.int64(types.int64, types.float64, types.float64, types.float64, _P, types.int64,
                          _P, types.int64, types.int64),
    "dense": types.void(types.int64, types.float64, types.float64, _P, types.int64, _P),
    # a threshold on that dense output, and the thresholds at a step's inner samples on it
    "dense_threshold": types.float64(types.int64, types.int64, types.float64, types.float64, types.float64,
                                     types.float64, _P, types.int64, _P),
    "dense_sample": types.void(types.int64, types.float64, types.float64, types.float64, _P, types.int64, _P,
                               types.int64),
}
if set(_SIGNATURES) != set(CALLBACK_ORDER):
    raise ImportError(f"callback signatures {sorted(_SIGNATURES)} != layout.CALLBACK_ORDER {sorted(CALLBACK_ORDER)}")
CALLBACK_SIGNATURES = {name: _SIGNATURES[name] for name in CALLBACK_ORDER}
