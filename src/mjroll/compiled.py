"""Compiled kernels: one Python source for the per-step arithmetic, compiled with numba.

The hot paths of a multibody run (the tyre force element, the EBM table lookup, the
loop's per-step sums and recording) are plain Python functions marked with
:func:`kernel`. numba compiles them to machine code with LLVM (no system C compiler
involved) and caches the result on disk, so a compile happens once per code version and
machine, not once per process (a sweep worker loads the cached code):

* cache folder: ``<cache>/numba/<key>``, where ``<cache>`` is ``$MJROLL_CACHE_DIR`` (else
  ``$XDG_CACHE_HOME/mjroll`` or ``~/.cache/mjroll``; ``MJROLL_CACHE_DIR=""`` disables the
  disk cache, every process then compiles) and ``<key>`` hashes numba's and Python's
  versions and the source of every kernel module (:data:`KERNEL_SOURCES`), so a change in
  any of them (a kernel that calls one in another file included) never loads stale code;
* ``MJROLL_PURE_PYTHON=1`` (or numba missing) runs the same functions interpreted: the
  reference for debugging and for machines where numba is unavailable. The arithmetic is
  the same operations in the same order (numba does not reorder or fuse floating-point
  operations unless asked, and calls the same C math library), so both give the same
  numbers (``tests/test_compiled.py``).

The module also holds what a compiled function needs to reach arrays it is not handed by
Python: :func:`bind` lays a tuple of arrays and scalars out as addresses (a uint64 array)
that compiled code turns back into arrays (:func:`f64v`, :func:`f64m`, :func:`i64v`,
:func:`f64s`, :func:`i64s`), and a registry that maps an ``mjData`` address to such a
binding, for the MuJoCo control callback (:func:`register_data`, :func:`lookup_data`,
:func:`install_control_callback`), which MuJoCo calls with nothing but its model and data.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import sys
import tempfile
import threading
from pathlib import Path

import numpy as np

from mjroll.resources import cache_root

#: Modules (relative to the package) that hold kernels; their sources key the disk cache.
KERNEL_SOURCES = ("compiled.py", "driver.py", "tyre/fast_kernel.py", "road/lookup.py",
                  "multibody/tyre_element.py", "multibody/stepper.py", "kcmap/kernels.py")

_PACKAGE_DIR = Path(__file__).resolve().parent


def _want_interpreted() -> tuple[bool, str | None]:
    if os.environ.get("MJROLL_PURE_PYTHON", "") not in ("", "0"):
        return True, "MJROLL_PURE_PYTHON is set"
    try:
        import numba  # noqa: F401
    except ImportError as exc:   # a platform numba does not support: the reference runs
        return True, f"numba is not available ({exc})"
    return False, None


#: True when the kernels run as plain Python (see the module docstring).
INTERPRETED, INTERPRETED_REASON = _want_interpreted()


def _source_key() -> str:
    import numba

    h = hashlib.sha256()
    h.update(f"{numba.__version__} {sys.version} {sys.platform}".encode())
    for rel in KERNEL_SOURCES:
        h.update(rel.encode())
        path = _PACKAGE_DIR / rel
        h.update(path.read_bytes() if path.is_file() else b"(missing)")
    return h.hexdigest()[:20]


_NUMBA_DIR: Path | None = None


def numba_cache_dir() -> Path | None:
    """The folder of the compiled kernels' disk cache (None: no disk cache)."""
    return _NUMBA_DIR


def _install_cache_locator() -> None:
    """Send the cache of mjroll's kernels (only theirs) to :func:`numba_cache_dir`."""
    global _NUMBA_DIR
    root = cache_root()
    if root is None:
        return
    from numba.core import caching

    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl")
    base = caching._CacheLocator
    mixin = caching._SourceFileBackedLocatorMixin
    folder = root / "numba" / _source_key()
    try:   # a read-only home: no disk cache (each process compiles), not an error
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
    except OSError:
        return
    _NUMBA_DIR = folder

    class MjrollCacheLocator(mixin, base):
        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            # one folder per package folder: file names repeat across folders
            self._cache_path = str(_NUMBA_DIR / Path(py_file).parent.name)

        def get_cache_path(self):
            return self._cache_path

        @classmethod
        def from_function(cls, py_func, py_file):
            try:
                Path(py_file).resolve().relative_to(_PACKAGE_DIR)
            except ValueError:
                return None    # not mjroll's: numba's own locators
            return super().from_function(py_func, py_file)

    impl._locator_classes.insert(0, MjrollCacheLocator)


_KERNELS: dict = {}


def kernel(fn=None, *, inline: bool = False, entry: bool = False):
    """Mark ``fn`` as a kernel: compiled with numba (``nopython``, disk-cached) unless
    :data:`INTERPRETED`, then ``fn`` itself. Memoised: one compiled function per source
    function, whoever asks (a module may compile a function of another module).
    ``inline=True``: inlined into its callers at numba's IR level (small helpers; saves
    one compilation per call site's argument types). ``entry=True``: callable from Python
    (the others are reached from compiled code only, which saves compiling a wrapper that
    unboxes their arguments)."""
    if fn is None:
        return lambda f: kernel(f, inline=inline, entry=entry)
    if INTERPRETED:
        return fn
    got = _KERNELS.get(fn)
    if got is None:
        _init_numba()
        import numba

        # no wrapper for calls from Python: every kernel is reached from compiled code
        # (the entries take addresses and floats); a wrapper would unbox the named arrays
        got = numba.njit(fn, cache=_NUMBA_DIR is not None, nogil=True, error_model="numpy",
                         inline="always" if inline else "never",
                         no_cpython_wrapper=not entry, no_cfunc_wrapper=True)
        _KERNELS[fn] = got
    return got


_CLONES: dict = {}


def kernel_calling(fn, *, inline: bool = False, entry: bool = False, **callees):
    """``fn`` as :func:`kernel`, with the plain Python functions it calls by the global
    names ``callees`` compiled too (as kernels): one source for a function that Python
    calls as it is, its callees plain (a multibody controller between the steps, say),
    and that compiled code calls compiled (the same law inside a compiled step). The
    compiled function is ``fn``'s own code object with those globals bound to kernels."""
    if INTERPRETED:
        return fn
    key = (fn, tuple(sorted((k, v) for k, v in callees.items())), inline, entry)
    got = _CLONES.get(key)
    if got is None:
        import types

        g = dict(fn.__globals__)
        for name, f in callees.items():
            g[name] = kernel(f)
        clone = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__,
                                   fn.__closure__)
        clone.__qualname__ = fn.__qualname__
        clone.__module__ = fn.__module__
        clone.__doc__ = fn.__doc__
        got = kernel(clone, inline=inline, entry=entry)
        _CLONES[key] = got
    return got


def compile_stats() -> dict:
    """Kernels compiled in this process and loaded from the disk cache, by name (the
    first run on a machine compiles; later processes should only load)."""
    out = {"compiled": [], "loaded": []}
    for fn, disp in _KERNELS.items():
        stats = disp.stats
        for _ in range(sum(stats.cache_misses.values())):
            out["compiled"].append(fn.__qualname__)
        for _ in range(sum(stats.cache_hits.values())):
            out["loaded"].append(fn.__qualname__)
    for cf in _CFUNCS:
        if cf.cache_hits:
            out["loaded"].append(cf.__name__)
        else:
            out["compiled"].append(cf.__name__)
    return out


_CFUNCS: list = []


def as_views(values):
    """``values`` (a NamedTuple) with every array replaced by a ``memoryview`` of it: what
    the interpreted kernels get (indexing a memoryview is about twice as fast as indexing
    an array and yields Python floats; the buffers are the same)."""
    def view(v):
        if not isinstance(v, np.ndarray):
            return v
        return memoryview(v).cast("B") if v.dtype == np.bool_ else memoryview(v)

    return type(values)(*(view(v) for v in values))

# -------------------------------------------------------------------------- bindings
# A binding is a uint64 array with three words per field of a tuple: an array's address and
# its two leading dimensions, or a scalar's bits (a float as IEEE-754 bits, an int as is).


def bind(values) -> np.ndarray:
    """Binding of the tuple ``values`` (C-contiguous float64/int64 arrays of 1 or 2
    dimensions, floats, ints): ``[length, (address or bits, rows, columns) per field]``.
    The arrays must outlive the binding."""
    out = np.zeros(1 + 3 * len(values), dtype=np.uint64)
    out[0] = len(out)
    for k, v in enumerate(values):
        o = 1 + 3 * k
        if isinstance(v, np.ndarray):
            if (v.dtype not in (np.float64, np.int64, np.uint64, np.bool_) or v.ndim > 2
                    or not v.flags.c_contiguous):
                raise TypeError(f"field {k}: C-contiguous float64/int64 arrays only, got "
                                f"{v.dtype} {v.shape}")
            out[o] = v.ctypes.data
            out[o + 1] = v.shape[0] if v.ndim else 1
            out[o + 2] = v.shape[1] if v.ndim == 2 else 1
        elif isinstance(v, (bool, int, np.integer)):
            out[o] = np.int64(v).view(np.uint64)
        else:
            out[o] = np.float64(v).view(np.uint64)
    return out


# Compile-side pieces, set up on first use by _init_numba (importing numba costs about
# 0.4 s, which a run that needs no kernel, a half-car run for example, does not pay). The
# helpers below are module-level functions (so numba can cache what uses them); the names
# they use are filled in by _init_numba before anything is compiled.
_READY = False
_REGISTRY_SIZE = 16
_REGISTRY_SYMBOL = "mjroll_control_registry_v1"
_REGISTRY = None
_carray = _f64_ptr = _i64_ptr = _u64_ptr = _u8_ptr = _bits_f64 = _registry_address = None
_LAZY = ("f64v", "f64m", "i64v", "u8v", "f64s", "i64s", "sub", "lookup_data",
         "voidptr_address")


def _f64v(b, k):
    return _carray(_f64_ptr(b[1 + 3 * k]), (b[2 + 3 * k],))


def _f64m(b, k):
    return _carray(_f64_ptr(b[1 + 3 * k]), (b[2 + 3 * k], b[3 + 3 * k]))


def _i64v(b, k):
    return _carray(_i64_ptr(b[1 + 3 * k]), (b[2 + 3 * k],))


def _u8v(b, k):
    """A bool array (mjModel's ``jnt_limited``...) as bytes, 0 or 1."""
    return _carray(_u8_ptr(b[1 + 3 * k]), (b[2 + 3 * k],))


def _f64s(b, k):
    return _bits_f64(b[1 + 3 * k])


def _i64s(b, k):
    return np.int64(b[1 + 3 * k])


def _sub(b, k):
    """The binding held in field ``k`` of the binding ``b``."""
    addr = b[1 + 3 * k]
    n = _carray(_u64_ptr(addr), (1,))[0]
    return _carray(_u64_ptr(addr), (n,))


def _lookup_data(data_address):
    reg = _carray(_u64_ptr(_registry_address()), (1 + 2 * _REGISTRY_SIZE,))
    for k in range(_REGISTRY_SIZE):
        if reg[1 + 2 * k] == data_address:
            return reg[2 + 2 * k]
    return np.uint64(0)


def binding_at(addr):
    """The binding at ``addr`` (compiled code only; the length is its first word)."""
    n = _carray(_u64_ptr(addr), (1,))[0]
    return _carray(_u64_ptr(addr), (n,))


def _init_numba() -> None:
    global _READY, _REGISTRY
    if _READY or INTERPRETED:
        return
    _READY = True
    _install_cache_locator()
    from llvmlite import binding as llb
    from llvmlite import ir
    from numba import carray, types
    from numba.extending import intrinsic

    def pointer_cast(ty, irty):
        @intrinsic
        def cast(typingctx, addr):
            def codegen(context, builder, signature, args):
                return builder.inttoptr(args[0], irty.as_pointer())
            return types.CPointer(ty)(addr), codegen
        return cast

    @intrinsic
    def bits_f64(typingctx, bits):
        def codegen(context, builder, signature, args):
            return builder.bitcast(args[0], ir.DoubleType())
        return types.float64(bits), codegen

    @intrinsic
    def voidptr_address(typingctx, ptr):
        def codegen(context, builder, signature, args):
            return builder.ptrtoint(args[0], ir.IntType(64))
        return types.uint64(ptr), codegen

    # The registry of the control callback, [capacity, (data address, binding address) x
    # 16], lives in memory that Python owns and is published to compiled code as a global
    # symbol: compiled code refers to it by name, so cached machine code finds it in a new
    # process too.
    _REGISTRY = (ctypes.c_uint64 * (1 + 2 * _REGISTRY_SIZE))()
    _REGISTRY[0] = _REGISTRY_SIZE
    llb.add_symbol(_REGISTRY_SYMBOL, ctypes.addressof(_REGISTRY))

    @intrinsic
    def registry_address(typingctx):
        def codegen(context, builder, signature, args):
            mod = builder.module
            try:
                gv = mod.get_global(_REGISTRY_SYMBOL)
            except KeyError:
                gv = ir.GlobalVariable(mod, ir.IntType(64), _REGISTRY_SYMBOL)
                gv.linkage = "external"
            return builder.ptrtoint(gv, ir.IntType(64))
        return types.uint64(), codegen

    g = globals()
    g.update(_carray=carray, _f64_ptr=pointer_cast(types.float64, ir.DoubleType()),
             _i64_ptr=pointer_cast(types.int64, ir.IntType(64)),
             _u64_ptr=pointer_cast(types.uint64, ir.IntType(64)),
             _u8_ptr=pointer_cast(types.uint8, ir.IntType(8)), _bits_f64=bits_f64,
             _registry_address=registry_address, voidptr_address=voidptr_address)
    g["binding_at"] = kernel(binding_at, inline=True)
    for name in ("f64v", "f64m", "i64v", "u8v", "f64s", "i64s", "sub", "lookup_data"):
        g[name] = kernel(g["_" + name], inline=True)


def __getattr__(name):
    # f64v, ... (the accessors of a binding for compiled code): set up numba on first use
    if name in _LAZY and not INTERPRETED:
        _init_numba()
        return globals()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_LOCK = threading.Lock()
_REGISTERED: dict = {}
_CALLBACK = {"count": 0, "previous": None}


def register_data(data_address: int, binding_address: int) -> None:
    """Let the control callback find the binding at ``binding_address`` for the mjData at
    ``data_address`` (up to 16 at once in a process, for runs in threads)."""
    _init_numba()
    with _LOCK:
        for k in range(_REGISTRY_SIZE):
            if _REGISTRY[1 + 2 * k] in (0, data_address):
                _REGISTRY[2 + 2 * k] = binding_address
                _REGISTRY[1 + 2 * k] = data_address
                _REGISTERED[data_address] = k
                return
    raise RuntimeError("more than 16 simultaneous compiled multibody runs in one process")


def unregister_data(data_address: int) -> None:
    with _LOCK:
        k = _REGISTERED.pop(data_address, None)
        if k is not None:
            _REGISTRY[1 + 2 * k] = 0
            _REGISTRY[2 + 2 * k] = 0


def install_control_callback(cfunc) -> None:
    """Install ``cfunc`` (a numba ``cfunc``) as MuJoCo's ``mjcb_control`` (reference
    counted; a callback installed before is put back by the last
    :func:`remove_control_callback`). MuJoCo calls it without the GIL, once per
    ``mj_step`` (``mj_step1``), after the velocity stage."""
    import mujoco

    with _LOCK:
        if _CALLBACK["count"] == 0:
            _CALLBACK["previous"] = mujoco.get_mjcb_control()
            mujoco.set_mjcb_control(cfunc.ctypes)
        _CALLBACK["count"] += 1


def remove_control_callback() -> None:
    import mujoco

    with _LOCK:
        _CALLBACK["count"] -= 1
        if _CALLBACK["count"] == 0:
            mujoco.set_mjcb_control(_CALLBACK["previous"])
            _CALLBACK["previous"] = None


def cfunc(signature):
    """numba ``cfunc`` with the kernels' cache (compiled code only)."""
    _init_numba()
    import numba

    def deco(fn):
        cf = numba.cfunc(signature, cache=_NUMBA_DIR is not None, nopython=True,
                         error_model="numpy")(fn)
        _CFUNCS.append(cf)
        return cf
    return deco
