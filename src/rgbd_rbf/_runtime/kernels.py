"""The package's numba kernels: compiled ahead of time once installed, just in time otherwise.

Every kernel module decorates its functions with :func:`kernel` instead of ``numba.njit``.
There are two ways to run them, and they give the same results bit for bit: the same numba
compiles the same functions, without ``fastmath``, so LLVM may not reorder or fuse float
operations.

* **Just in time** (always available). ``kernel`` returns ``numba.njit(cache=True)`` of the
  function, and numba's on-disk cache keeps the machine code between runs. Starting numba
  costs a process about 0.7 s of CPU even when every kernel is cached (its import, SciPy's
  BLAS check, its typing registries), more than the rest of a ``classify`` run.
* **Ahead of time** (after ``rgbd-rbf compile``, see :func:`compile_kernels`). Every *entry*
  kernel, a function that Python code calls, declares its argument types
  (``@kernel("f4[:, ::1], b1[::1], f4")``, numba's own type syntax; ``const`` before an array
  that the kernel only reads accepts read-only arrays there). ``numba.pycc`` compiles
  them all into one extension module in the cache folder, named after a key of the kernel
  sources, NumPy, Python and the CPU. A process that finds the module of its key loads it in
  milliseconds and never imports numba. Each call of an entry kernel checks its arguments
  first: the NumPy dtype, the dimensions, C-contiguity where declared, writeable and aligned
  arrays, and scalars of exactly the declared kind (a Python ``float`` is ``f8``, a
  ``np.float32`` is ``f4``, a Python ``int`` is ``i8``, a ``bool`` is ``b1``), which is what
  would select the same numba specialisation. A call that matches runs the compiled code.
  Anything else (other types, keyword arguments, an inner kernel called from Python) starts numba
  and runs the just-in-time dispatcher, exactly as if the module were absent.

A module whose key does not match (changed sources, another NumPy or Python) is never loaded:
it is stale, not wrong, and ``rgbd-rbf compile`` replaces it. ``RGBD_RBF_KERNELS=jit`` in the
environment ignores the compiled module altogether; ``auto`` (the default) lets the CLI build a
missing one in the background (`rgbd_rbf._runtime.autocompile`), ``manual`` leaves that to
``rgbd-rbf compile``.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.machinery
import importlib.util
import os
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any, TypeVar, cast

import numpy as np

from rgbd_rbf._runtime.cachedir import cache_root
from rgbd_rbf._runtime.limits import check_readable

__all__ = [
    "KERNEL_FILES",
    "compile_kernels",
    "compiled_path",
    "kernel",
    "kernels_compiled",
    "up_to_date",
]

#: every file whose functions go through `kernel`, relative to the package
KERNEL_FILES = (
    "features/_grouped.py",
    "features/_ordered.py",
    "features/_outline_kernels.py",
    "features/_score_kernels.py",
    "features/_surface_kernels.py",
    "geometry/camera.py",
    "rbf/_kernels.py",
    "segmentation/_components.py",
    "segmentation/_container_kernels.py",
    "segmentation/_convexity_kernels.py",
    "segmentation/_masks.py",
    "segmentation/_merge_kernels.py",
    "segmentation/_occlusion_kernels.py",
    "segmentation/_ransac.py",
    "segmentation/_region_kernels.py",
    "segmentation/_support_kernels.py",
)
# hashed into the key with the kernels
_BUILD_FILES = ("_runtime/kernels.py", "_runtime/build.py")
_PACKAGE = Path(__file__).resolve().parent.parent  # the rgbd_rbf package folder
_MODE_VARIABLE = "RGBD_RBF_KERNELS"

# scalar kinds of the signature syntax -> the Python types numba's typeof maps to exactly them
_SCALARS: dict[str, tuple[type, ...]] = {
    "b1": (bool, np.bool_),
    "u1": (np.uint8,),
    "i4": (np.int32,),
    "i8": (int, np.int64),
    "f4": (np.float32,),
    "f8": (float, np.float64),
}
_INT64 = (-(2**63), 2**63)


class _Array:
    """What an array argument must be: dtype, dimensions, C-contiguity, writeable unless const."""

    __slots__ = ("const", "contiguous", "dtype", "ndim")

    def __init__(self, code: str, dims: str, const: bool = False) -> None:
        axes = [a.strip() for a in dims.split(",")]
        if code not in _SCALARS or not axes or any(a not in (":", "::1") for a in axes):
            raise ValueError(f"not an array type of the kernel syntax: {code}[{dims}]")
        self.dtype = np.dtype(_SCALARS[code][-1])
        self.ndim = len(axes)
        self.contiguous = axes[-1] == "::1"
        self.const = const

    def accepts(self, value: object) -> bool:
        if not isinstance(value, np.ndarray):
            return False
        dtype = value.dtype
        if dtype is not self.dtype and dtype != self.dtype:  # builtin dtypes are singletons
            return False
        flags = value.flags
        return bool(
            value.ndim == self.ndim
            and (flags.writeable or self.const)
            and flags.aligned
            and (flags.c_contiguous or not self.contiguous)
        )


class _Scalar:
    """What a scalar argument must be: one of the Python/NumPy types of its kind."""

    __slots__ = ("code", "types")

    def __init__(self, code: str) -> None:
        if code not in _SCALARS:
            raise ValueError(f"not a scalar type of the kernel syntax: {code}")
        self.code = code
        self.types = _SCALARS[code]

    def accepts(self, value: object) -> bool:
        if type(value) not in self.types:
            return False
        return not isinstance(value, int) or _INT64[0] <= value < _INT64[1]


def parse_arguments(signature: str) -> tuple[_Array | _Scalar, ...]:
    """Split a kernel signature (``"f4[:, ::1], b1, i8"``) into one check per argument.

    ``const`` before an array type says the kernel never writes it, so a read-only array (a
    model's arrays read from its file, a bag's image buffer) is accepted there; a test
    compiles every such kernel with those arguments typed read-only, which numba refuses for
    a kernel that writes them.

    Examples
    --------
    >>> [type(c).__name__ for c in parse_arguments("const f4[:, ::1], b1, i8[:]")]
    ['_Array', '_Scalar', '_Array']
    """
    checks: list[_Array | _Scalar] = []
    depth, start = 0, 0
    text = signature + ","
    for i, ch in enumerate(text):
        depth += (ch == "[") - (ch == "]")
        if ch == "," and depth == 0:
            item = text[start:i].strip()
            start = i + 1
            const = item.startswith("const ")
            item = item.removeprefix("const ").strip()
            if "[" in item:
                code, _, dims = item.partition("[")
                checks.append(_Array(code.strip(), dims.rstrip("]"), const))
            elif const:
                raise ValueError(f"only an array can be const: {item}")
            else:
                checks.append(_Scalar(item))
    return tuple(checks)


def numba_syntax(signature: str) -> str:
    """Return a kernel signature as numba reads it: without the ``const`` markers.

    Examples
    --------
    >>> numba_syntax("const f8[:, ::1], f8, f8[::1]")
    'f8[:, ::1], f8, f8[::1]'
    """
    return signature.replace("const ", "")


class _Kernel:
    """A kernel while numba is not started: the compiled entry points, else numba's dispatcher."""

    def __init__(self, func: Callable[..., Any], signatures: tuple[str, ...], nogil: bool) -> None:
        functools.update_wrapper(self, func)
        self.py_func = func
        self.signatures = signatures
        self.nogil = nogil
        base = f"{func.__module__.replace('.', '_')}__{func.__name__}"
        # one exported entry point per declared signature, tried in the declared order
        self.export_names = tuple(f"{base}__{i}" for i in range(len(signatures)))
        self.checks = tuple(parse_arguments(s) for s in signatures)
        self.compiled: tuple[Callable[..., Any] | None, ...] = ()
        # what a call tries, in the declared order: the entry points found, with their checks
        self.entries: tuple[tuple[Callable[..., Any], tuple[_Array | _Scalar, ...]], ...] = ()
        self.dispatcher: Any = None

    def load(self, module: ModuleType) -> None:
        """Take this kernel's entry points from a compiled module (absent ones stay None)."""
        self.compiled = tuple(getattr(module, name, None) for name in self.export_names)
        self.entries = tuple(
            (c, checks) for c, checks in zip(self.compiled, self.checks, strict=True) if c
        )

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        if not kwargs:
            # a loop, not all() over a generator: a frame makes ~90 calls, and the checks
            # were most of a small kernel's cost
            for compiled, checks in self.entries:
                if len(args) != len(checks):
                    continue
                for check, arg in zip(checks, args):  # noqa: B905 - lengths are equal
                    if not check.accepts(arg):
                        break
                else:
                    return compiled(*args)
        if not _state["numba"]:  # a dispatcher alone would type inner calls as stand-ins
            _start_numba()
        return self.dispatcher(*args, **kwargs)


_KERNELS: list[_Kernel] = []
F = TypeVar("F", bound=Callable[..., Any])
_state: dict[str, Any] = {"module": None, "numba": False, "loaded": False}


def kernel(*signatures: str, nogil: bool = True) -> Callable[[F], F]:
    """Decorate a numba kernel: ``signatures`` give an entry kernel's argument types.

    Parameters
    ----------
    *signatures : str
        The argument types of a function Python code calls, in numba's syntax restricted to
        ``b1 u1 i4 i8 f4 f8`` scalars and their arrays (``f4[:, ::1]`` is C-contiguous,
        ``f8[:]`` any layout); one string per set of types it is called with. Inner kernels,
        called only from other kernels, give none.
    nogil : bool, default True
        numba's ``nogil`` for the just-in-time dispatcher.

    Returns
    -------
    callable
        A decorator. Without a loaded compiled module (or once numba has started) it returns
        ``numba.njit(cache=True, nogil=nogil)`` of the function, as before; with one, a
        callable that runs the compiled code for matching arguments and numba otherwise.
    """

    def decorate(func: F) -> F:
        record = _Kernel(func, signatures, nogil)
        _KERNELS.append(record)
        module = _compiled_module()
        if module is None or _state["numba"]:
            return cast(F, _jit(record))
        record.load(module)
        return cast(F, record)  # called like the function it stands for

    return decorate


def _jit(record: _Kernel) -> Any:
    import numba

    record.dispatcher = numba.njit(cache=True, nogil=record.nogil)(record.py_func)
    _unsaved_when_refused(record.dispatcher)
    return record.dispatcher


def _unsaved_when_refused(dispatcher: Any) -> None:
    """Let a dispatcher's machine code go unsaved when numba's cache cannot be written.

    The cache only spares the next process a compilation, but numba raises a refused write
    (a full disk) from the kernel's first call of a signature, where it would fail a frame or
    a manifest row that has nothing wrong with it. numba removes its temporary file first.
    """
    cache: Any = getattr(dispatcher, "_cache", None)  # numba's FunctionCache (cache=True)
    save = getattr(cache, "save_overload", None)
    if save is None:
        return

    def save_overload(signature: Any, data: Any) -> None:
        with contextlib.suppress(OSError):
            save(signature, data)

    cache.save_overload = save_overload


def _start_numba() -> None:
    """Give every kernel its dispatcher and put the dispatchers in the kernel modules' names.

    numba resolves a kernel's calls of other kernels through its module's globals at compile
    time, so those globals must hold dispatchers, not the `_Kernel` stand-ins.
    """
    _state["numba"] = True
    for record in _KERNELS:
        if record.dispatcher is None:
            _jit(record)
    by_function = {id(r): r for r in _KERNELS}
    for name in {r.py_func.__module__ for r in _KERNELS}:
        namespace = vars(sys.modules[name])
        for attr, value in list(namespace.items()):
            stand_in = by_function.get(id(value))
            if stand_in is not None:
                namespace[attr] = stand_in.dispatcher


def _cpu_flags() -> str:
    """Return the CPU's feature flags (Linux): a module never runs on a CPU it was not built for."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                if line.startswith(("flags", "Features")):
                    return line.split(":", 1)[-1].strip()
    except OSError:
        pass
    return ""


def _numba_version_text() -> bytes:
    spec = importlib.util.find_spec("numba")
    if spec is None or not spec.submodule_search_locations:
        return b""
    try:
        return (Path(spec.submodule_search_locations[0]) / "_version.py").read_bytes()
    except OSError:
        return b""


@functools.lru_cache(maxsize=1)
def _key() -> str:
    digest = hashlib.sha256()
    for relative in _BUILD_FILES + KERNEL_FILES:  # how the module is built, and what
        digest.update(relative.encode() + b"\0" + (_PACKAGE / relative).read_bytes())
    machine = os.uname().machine if hasattr(os, "uname") else ""
    platform = f"{np.__version__}|{sys.version}|{sys.platform}|{machine}|{_cpu_flags()}"
    digest.update(platform.encode() + _numba_version_text())
    return digest.hexdigest()[:20]


def _module_name() -> str:
    return f"_rgbd_rbf_kernels_{_key()}"


def compiled_path() -> Path:
    """Where this installation's compiled kernel module is (or would be) stored.

    Examples
    --------
    >>> compiled_path().parent.name
    'kernels'
    """
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    return cache_root() / "kernels" / f"{_module_name()}{suffix}"


def _compiled_module() -> ModuleType | None:
    if not _state["loaded"]:
        _state["loaded"] = True
        if _mode() != "jit":
            _state["module"] = _load(compiled_path())
    module: ModuleType | None = _state["module"]
    return module


def _digest_path(path: Path) -> Path:
    """Return the digest file beside a module: its name without the suffix, then ``.digest``."""
    return path.with_name(path.name.split(".", 1)[0] + ".digest")


def _digest(data: bytes) -> str:
    return hashlib.blake2b(data, digest_size=32).hexdigest()


def up_to_date() -> bool:
    """Whether this installation's compiled module is there, whole (its digest matches).

    Examples
    --------
    >>> isinstance(up_to_date(), bool)
    True
    """
    path = compiled_path()
    try:
        return _digest(_read(path)) == _read(_digest_path(path)).decode().strip()
    except (OSError, UnicodeDecodeError):
        return False


def _read(path: Path) -> bytes:
    """Return the bytes of a regular file (a named pipe or device in the cache is refused)."""
    return check_readable(path, what="a compiled kernel file").read_bytes()


def _load(path: Path) -> ModuleType | None:
    """Import the compiled module at ``path`` if it is there and whole, else None.

    The file is checked against the digest written beside it at build time (about 2 ms):
    loading a truncated shared library is not an ImportError but a crash (SIGBUS).
    """
    if not path.is_file():
        return None
    try:
        whole = _digest(_read(path)) == _read(_digest_path(path)).decode().strip()
    except (OSError, UnicodeDecodeError) as exc:
        _skip(path, f"no readable digest beside it: {exc}")
        return None
    if not whole:
        _skip(path, "its digest does not match: the file is damaged")
        return None
    spec = importlib.util.spec_from_file_location(_module_name(), path)
    if spec is None or spec.loader is None:
        _skip(path, "not an extension module")
        return None
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except ImportError as exc:
        _skip(path, str(exc))
        return None
    return module


def _skip(path: Path, why: str) -> None:
    """Run as without the module, and say how to rebuild it."""
    rebuild = "`rgbd-rbf compile --force` rebuilds them"
    warnings.warn(f"{path}: compiled kernels not loaded ({why}); {rebuild}", RuntimeWarning, 3)


def ran_without_module() -> bool:
    """Whether this process decorated kernels and found no compiled module to run them with."""
    return bool(_state["loaded"]) and _state["module"] is None and _mode() != "jit"


def _mode() -> str:
    return os.environ.get(_MODE_VARIABLE, "auto")


def kernels_compiled() -> bool:
    """Whether this process runs entry kernels from the compiled module (see the module doc).

    Examples
    --------
    >>> isinstance(kernels_compiled(), bool)
    True
    """
    return _compiled_module() is not None and not _state["numba"]


def _import_kernel_modules() -> None:
    for relative in KERNEL_FILES:
        importlib.import_module("rgbd_rbf." + relative[: -len(".py")].replace("/", "."))


def compile_kernels(*, force: bool = False, verbose: bool = False) -> tuple[Path, bool]:
    """Compile every entry kernel ahead of time (see `rgbd_rbf._runtime.build.compile_kernels`).

    Returns
    -------
    (Path, bool)
        The module's path, and whether it was built now (False: it was already there).
    """
    from rgbd_rbf._runtime.build import compile_kernels as build

    return build(force=force, verbose=verbose)
