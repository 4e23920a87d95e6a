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
Python: :func:`bind` lays a named tuple of arrays and scalars out as addresses (a uint64
array) that compiled code reads as the tuple, field by field where it is used
(:func:`reader`, :mod:`mjroll.compiled_numba`: one word passed between kernels instead of
the tuple's hundreds), and a registry that maps an ``mjData`` address to such a binding,
for the MuJoCo control callback (:func:`register_data`, :func:`lookup_data`,
:func:`install_control_callback`), which MuJoCo calls with nothing but its model and data.

What a first run compiles, and what that costs: ``docs/multibody_sim.md``, "Compile cost";
:class:`Warmup` compiles a run's kernels in the background while the run prepares, with a
one-line notice on stderr.
"""

from __future__ import annotations

import ctypes
import gc
import hashlib
import os
import sys
import tempfile
import threading
from pathlib import Path

import numpy as np

from mjroll.resources import cache_root

#: Modules (relative to the package) that hold kernels; their sources key the disk cache.
KERNEL_SOURCES = ("compiled.py", "compiled_numba.py", "driver.py", "tyre/fast_kernel.py",
                  "road/lookup.py", "multibody/tyre_element.py", "multibody/stepper.py",
                  "kcmap/kernels.py")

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

    ``inline=True``: inlined into its callers at numba's IR level, for small helpers only:
    numba copies the callee's whole IR into every call site (a copy whose cost grows with
    the square of the callee's size), so a kernel of any size is called, not inlined (its
    named arrays are passed as a binding, one word: :func:`reader`).
    ``entry=True``: callable from Python (the others are reached from compiled code only,
    which saves compiling a wrapper that unboxes their arguments).

    No kernel allocates: their arrays are views of memory that Python owns, so they are
    compiled without numba's reference counting (``_nrt=False``), which would otherwise
    emit an increment and a decrement for every array of a named tuple at every use."""
    if fn is None:
        return lambda f: kernel(f, inline=inline, entry=entry)
    if INTERPRETED:
        return fn
    got = _KERNELS.get(fn)
    if got is None:
        _init_numba()
        import numba

        got = numba.njit(fn, cache=_NUMBA_DIR is not None, nogil=True, error_model="numpy",
                         inline="always" if inline else "never", _nrt=False,
                         no_cpython_wrapper=not entry, no_cfunc_wrapper=True)
        _KERNELS[fn] = got
    return got


_READERS: dict = {}


def reader(cls, flat: bool = False):
    """The compiled function that reads a binding (a uint64 array, :func:`bind`) of the
    named tuple class ``cls`` as a :class:`mjroll.compiled_numba.Bound`: a value whose
    attributes are the tuple's fields (``A.fz_N``), read from the binding where they are
    used. ``flat``: for a run on the flat road, the code of the kernels marked
    :func:`route_only` left out of whatever is compiled for it. Interpreted, a function
    that refuses (bindings are for compiled code)."""
    if INTERPRETED:
        def refuse(b):
            raise RuntimeError("bindings are read by compiled code only")
        return refuse
    got = _READERS.get((cls, flat))
    if got is None:
        _init_numba()
        from mjroll import compiled_numba

        got = _READERS[(cls, flat)] = compiled_numba.reader(cls, field_kinds(cls), flat)
    return got


def route_only(default=None):
    """Decorator (outside :func:`kernel`) of a kernel ``f(A, x)`` that only a run on a
    route calls (it queries the route's tables): in code compiled for a flat-road binding
    (``reader(cls, flat=True)``) a call of it is ``default`` and it is not compiled at all
    (nor the road query it calls). Interpreted, the function itself. A flat-road run
    must never need it: its callers call it when ``A.road_on`` only."""
    def deco(fn):
        if INTERPRETED:
            return fn
        _init_numba()
        from mjroll.compiled_numba import route_only as stand_in

        return stand_in(fn, default)
    return deco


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

# ----------------------------------------------------------------- compiling ahead of a run
#: the program that says so (the command line's name)
_PROG = "mjroll"
#: the notice of a compile is printed when its estimate is above this many seconds (None:
#: never); the command line's ``--quiet`` raises it to 5 s
NOTICE_ABOVE_S: list = [0.0]


def set_compile_notice(above_s: float | None) -> None:
    """Print the one-line notice of a compile (:class:`Warmup`) only when it is expected
    to last more than ``above_s`` seconds; None: never."""
    NOTICE_ABOVE_S[0] = above_s


def announce(what: str, estimate_s: float) -> None:
    """The one-line notice on stderr of a first-run cost (``what``, then the estimate and
    the closing parenthesis: ``what, about N s) ...``), printed when ``estimate_s`` is above
    the threshold of :func:`set_compile_notice`."""
    above = NOTICE_ABOVE_S[0]
    if above is not None and estimate_s > above:
        print(f"{_PROG}: {what}, about {estimate_s:.0f} s) ...", file=sys.stderr, flush=True)


def compiled_before(name: str) -> bool:
    """True when the kernels of the set ``name`` were compiled into the disk cache by an
    earlier process (the cache key covers the code and numba, so they load, not compile)."""
    if INTERPRETED:
        return True
    marker = _marker_path(name)
    return marker is not None and marker.is_file()


def _marker_path(name: str) -> Path | None:
    """The file whose presence says that the set ``name`` is in the disk cache (beside
    the kernels: the cache key covers it too)."""
    _init_numba()
    return None if _NUMBA_DIR is None else _NUMBA_DIR / f"compiled-{name}"


#: the interpreter's switch interval while a :class:`Warmup` runs, s
SWITCH_INTERVAL_S = 1e-4


class Warmup:
    """``build()``, a function that compiles (or loads from the disk cache) the kernel set
    ``name``, run in a background thread, so that it overlaps the work a run does before
    its first step (the EBM table, the model, the conventional reference): numba releases
    the GIL while LLVM optimises and generates code, and numpy while it computes. When the
    set is not in the cache, one line on stderr says so first, with ``estimate_s`` (the
    time measured on a 2-core machine, ``benchmarks/bench_readme.py``). While it runs:

    * Python's cyclic garbage collector is paused (numba's IR is a graph of many small
      objects: collecting it while it grows costs about a tenth of the compile);
    * the interpreter's switch interval is 0.1 ms instead of 5 ms: numba's passes hold the
      GIL, and a thread that runs numpy (the EBM table: thousands of operations that each
      release the GIL for a fraction of a millisecond) would otherwise wait up to 5 ms for
      it after every one, which made the table's build several times slower than alone.

    :meth:`wait` joins the thread; should the compile fail there, the kernel compiles again
    where it is first called and its error is raised in that place."""

    def __init__(self, name: str, build, what: str, estimate_s: float):
        self.name = name
        self.compiling = not compiled_before(name)
        if self.compiling:
            announce(f"compiling {what} for this machine (once", estimate_s)
        self.error: BaseException | None = None
        self.seconds: float | None = None
        self._thread = threading.Thread(target=self._run, args=(build,), daemon=True,
                                        name=f"mjroll-compile-{name}")
        self._thread.start()

    def _run(self, build) -> None:
        import time

        t0 = time.perf_counter()
        paused = self.compiling and gc.isenabled()
        if paused:
            gc.disable()
        switch = sys.getswitchinterval()
        sys.setswitchinterval(min(switch, SWITCH_INTERVAL_S))
        try:
            build()
            marker = _marker_path(self.name) if self.compiling else None
            if marker is not None:
                try:
                    marker.touch()
                except OSError:
                    pass
        except BaseException as exc:   # raised again by the run's own first call
            self.error = exc
        finally:
            sys.setswitchinterval(switch)
            if paused:
                gc.enable()
            self.seconds = time.perf_counter() - t0

    def wait(self) -> None:
        self._thread.join()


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


#: what a field of a bound named tuple holds, by its annotation: (dtype, dimensions) of an
#: array, or a scalar's type (compiled code reads each field as its kind says)
FIELD_KINDS = {"FMat": (np.float64, 2), "FVec": (np.float64, 1), "IVec": (np.int64, 1),
               "BVec": (np.bool_, 1), "float": float, "int": int}


def field_kinds(cls) -> tuple[str, ...] | None:
    """The kind (a key of :data:`FIELD_KINDS`) of every field of the named tuple class
    ``cls``, from its annotations; None for a plain tuple."""
    fields = getattr(cls, "_fields", None)
    if fields is None:
        return None
    out = []
    for name in fields:
        ann = cls.__annotations__.get(name)
        ann = getattr(ann, "__forward_arg__", ann)
        if ann in (float, int):   # annotations not postponed (no ``from __future__``)
            ann = ann.__name__
        if not isinstance(ann, str) or ann not in FIELD_KINDS:
            raise TypeError(f"{cls.__qualname__}.{name}: a bound field is annotated with one "
                            f"of {', '.join(FIELD_KINDS)}, got {ann!r}")
        out.append(ann)
    return tuple(out)


def _check_kind(cls, name, kind, v) -> None:
    want = FIELD_KINDS[kind]
    if isinstance(want, tuple):
        ok = isinstance(v, np.ndarray) and v.dtype == want[0] and v.ndim == want[1]
    elif want is float:
        ok = isinstance(v, (float, np.floating))
    else:
        ok = isinstance(v, (bool, int, np.integer))
    if not ok:
        got = f"{v.dtype} {v.shape}" if isinstance(v, np.ndarray) else type(v).__name__
        raise TypeError(f"{cls.__qualname__}.{name} is bound as {kind}, got {got}")


def bind(values) -> np.ndarray:
    """Binding of the tuple ``values`` (C-contiguous float64/int64 arrays of 1 or 2
    dimensions, floats, ints): ``[length, (address or bits, rows, columns) per field]``.
    The arrays must outlive the binding. A named tuple's fields must be of the kinds their
    annotations say (:func:`field_kinds`), which is how compiled code reads them."""
    kinds = field_kinds(type(values))
    out = np.zeros(1 + 3 * len(values), dtype=np.uint64)
    out[0] = len(out)
    for k, v in enumerate(values):
        if kinds is not None:
            _check_kind(type(values), values._fields[k], kinds[k], v)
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
# they use are filled in by _init_numba before anything is compiled. A binding's named
# tuple is read by :func:`reader`; these reach the bindings themselves.
_READY = False
_REGISTRY_SIZE = 16
_REGISTRY_SYMBOL = "mjroll_control_registry_v1"
_REGISTRY = None
_view_u64 = _first_word = _registry_address = None
_LAZY = ("sub", "lookup_data", "voidptr_address", "call_address")


def _sub(b, k):
    """The binding held in field ``k`` of the binding ``b``."""
    return binding_at(b[1 + 3 * k])


def _lookup_data(data_address):
    reg = _view_u64(_registry_address(), 1 + 2 * _REGISTRY_SIZE, 1)
    for k in range(_REGISTRY_SIZE):
        if reg[1 + 2 * k] == data_address:
            return reg[2 + 2 * k]
    return np.uint64(0)


def binding_at(addr):
    """The binding at ``addr`` (compiled code only; the length is its first word)."""
    return _view_u64(addr, _first_word(addr), 1)


def _init_numba() -> None:
    global _READY, _REGISTRY
    if _READY or INTERPRETED:
        return
    _READY = True
    _install_cache_locator()
    from llvmlite import binding as llb
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    from mjroll.compiled_numba import call_address, first_word, view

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
    g.update(_view_u64=view(types.uint64, 1), _first_word=first_word,
             _registry_address=registry_address, voidptr_address=voidptr_address,
             call_address=call_address)
    g["binding_at"] = kernel(binding_at, inline=True)
    for name in ("sub", "lookup_data"):
        g[name] = kernel(g["_" + name], inline=True)


def __getattr__(name):
    # sub, lookup_data, voidptr_address, call_address (compiled code only): set up numba on
    # first use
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
                         error_model="numpy", _nrt=False)(fn)
        _CFUNCS.append(cf)
        return cf
    return deco
