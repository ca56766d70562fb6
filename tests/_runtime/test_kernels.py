"""The kernels' two ways to run (`rgbd_rbf._runtime.kernels`): argument checks, registry, errors.

The compiled module itself is built and compared with numba's just-in-time kernels on real
frames in `test_build.py`; here are the parts that need no C compiler.
"""

from __future__ import annotations

import ast
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import rgbd_rbf
from rgbd_rbf._runtime import build as _compiled_build
from rgbd_rbf._runtime import kernels as _compiled
from rgbd_rbf._runtime.kernels import KERNEL_FILES, parse_arguments
from rgbd_rbf.cli import main
from rgbd_rbf.errors import BuildError, MissingExtraError

PACKAGE = Path(rgbd_rbf.__file__).parent


def _accepts(signature: str, *args: object) -> list[bool]:
    return [c.accepts(a) for c, a in zip(parse_arguments(signature), args, strict=True)]


def test_an_array_must_have_the_declared_dtype_dimensions_and_layout():
    c = np.zeros((4, 3), np.float32)
    assert _accepts("f4[:, ::1]", c) == [True]
    assert _accepts("f4[:, ::1]", c.astype(np.float64)) == [False]  # dtype
    assert _accepts("f4[:, ::1]", c.ravel()) == [False]  # dimensions
    assert _accepts("f4[:, ::1]", c[:, ::2]) == [False]  # not C-contiguous
    assert _accepts("f4[:, :]", c[:, ::2]) == [True]  # any layout declared
    assert _accepts("f4[:, ::1]", c.tolist()) == [False]  # not an array
    assert _accepts("f4[:, ::1]", c.astype(">f4")) == [False]  # byte order is the dtype's


def test_a_read_only_or_unaligned_array_goes_to_numba():
    ro = np.zeros(8, np.float64)
    ro.flags.writeable = False
    assert _accepts("f8[::1]", ro) == [False]
    assert _accepts("const f8[::1]", ro) == [True]  # declared as only read by the kernel
    raw = np.zeros(8 * 8 + 1, np.uint8)
    unaligned = raw[1:].view(np.float64)
    assert not unaligned.flags.aligned
    assert _accepts("f8[::1]", unaligned) == [False]


def test_a_scalar_must_be_what_numba_would_type_as_the_declared_kind():
    assert _accepts("f4, f8, i8, b1", np.float32(1), 1.0, 3, True) == [True] * 4
    # a Python float is float64 to numba, a bool is not an integer, an int is not a float
    assert _accepts("f4, i8, f8", 1.0, True, 1) == [False, False, False]
    assert _accepts("i8, i8, f8", np.int64(2), 2**63, np.float64(2)) == [True, False, True]
    assert _accepts("b1, u1, i4", np.bool_(False), np.uint8(3), np.int32(3)) == [True] * 3


@pytest.mark.parametrize(
    ("signature", "problem"),
    [
        ("f3[:]", "array type"),
        ("f4[:, 2]", "array type"),
        ("float", "scalar type"),
        ("const f8", "only an array"),
    ],
)
def test_a_signature_outside_the_syntax_is_refused(signature, problem):
    with pytest.raises(ValueError, match=problem):
        parse_arguments(signature)


def _decorated(path: Path) -> list[tuple[str, ast.expr]]:
    """(function name, decorator) of every decorated top-level function of a source file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [
        (node.name, deco)
        for node in tree.body
        if isinstance(node, ast.FunctionDef)
        for deco in node.decorator_list
    ]


def _numba_imports(path: Path) -> list[str]:
    """The numba modules a source file imports, anywhere in it."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.split(".")[0] == "numba"]
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "numba":
            found.append(str(node.module))
    return found


def test_every_kernel_goes_through_the_registry_and_no_module_calls_numba_itself():
    for path in PACKAGE.rglob("*.py"):
        if path.relative_to(PACKAGE).as_posix() not in ("_runtime/kernels.py", "_runtime/build.py"):
            assert _numba_imports(path) == [], path
    names = {
        f"{rel[:-3].replace('/', '.')}:{name}"
        for rel in KERNEL_FILES
        for name, deco in _decorated(PACKAGE / rel)
        if isinstance(deco, ast.Call) and getattr(deco.func, "id", "") == "kernel"
    }
    _compiled._import_kernel_modules()
    registered = {
        f"{k.py_func.__module__.removeprefix('rgbd_rbf.')}:{k.py_func.__name__}"
        for k in _compiled._KERNELS
    }
    assert names == registered
    assert len(names) > 50
    # and every file that declares a kernel is hashed into the key
    declaring = {n.split(":")[0].replace(".", "/") + ".py" for n in names}
    assert declaring == set(KERNEL_FILES)


def _numba_types(signature: str, read_only: set[int]) -> tuple:
    from numba.core import sigutils

    args, _ = sigutils.normalize_signature(f"({_compiled.numba_syntax(signature)},)")
    return tuple(t.copy(readonly=True) if i in read_only else t for i, t in enumerate(args))


def _const_positions(signature: str) -> set[int]:
    checks = parse_arguments(signature)
    return {i for i, c in enumerate(checks) if getattr(c, "const", False)}


def test_every_declared_signature_is_one_numba_accepts():
    _compiled._import_kernel_modules()
    declared = 0
    for record in _compiled._KERNELS:
        for signature in record.signatures:
            assert len(_numba_types(signature, set())) == len(parse_arguments(signature))
            declared += 1
    assert declared >= 30


@pytest.fixture
def numba_started(monkeypatch):
    """Every kernel with numba's dispatcher, undone after the test.

    numba types a kernel's calls of other kernels through its module's globals, so those must
    hold dispatchers (numba's on-disk cache can hide this on a machine that compiled before);
    the rest of the session keeps running the compiled module.
    """
    _compiled._import_kernel_modules()
    monkeypatch.setitem(_compiled._state, "numba", _compiled._state["numba"])
    for record in _compiled._KERNELS:
        monkeypatch.setattr(record, "dispatcher", record.dispatcher)
    for name in {r.py_func.__module__ for r in _compiled._KERNELS}:
        module = sys.modules[name]
        for attr, value in list(vars(module).items()):
            if isinstance(value, _compiled._Kernel):
                monkeypatch.setattr(module, attr, value)
    _compiled._start_numba()


def test_a_const_argument_is_one_the_kernel_never_writes(numba_started):
    # numba refuses to compile a write into a read-only array: compiling each kernel with its
    # const arguments typed read-only proves the compiled code may be handed read-only memory
    checked = 0
    for record in _compiled._KERNELS:
        for signature in record.signatures:
            const = _const_positions(signature)
            if const:
                record.dispatcher.compile(_numba_types(signature, const))
                checked += 1
    assert checked >= 6


def test_the_read_only_check_refuses_a_kernel_that_writes(numba_started):
    from numba.core.errors import TypingError

    from rgbd_rbf.rbf._kernels import _exp_arguments

    record = next(k for k in _compiled._KERNELS if k.py_func is _exp_arguments.py_func)
    with pytest.raises(TypingError, match="readonly"):  # its output, marked read-only
        record.dispatcher.compile(_numba_types(record.signatures[0], {3}))


def test_the_module_path_is_keyed_and_in_the_cache_folder(monkeypatch, tmp_path):
    monkeypatch.setenv("RGBD_RBF_CACHE", str(tmp_path))
    path = _compiled.compiled_path()
    assert path.parent == tmp_path / "kernels"
    assert path.name.startswith("_rgbd_rbf_kernels_") and len(_compiled._key()) == 20


def test_compile_check_says_when_nothing_is_compiled(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("RGBD_RBF_CACHE", str(tmp_path))
    assert main(["compile", "--check"]) == 1
    assert capsys.readouterr().out.strip().endswith(": not compiled")


def test_a_failing_compiler_is_one_line_and_exit_code_1(monkeypatch, tmp_path, capsys):
    from numba.core.errors import NumbaPendingDeprecationWarning
    from setuptools.errors import CompileError

    with warnings.catch_warnings():  # pycc is pending deprecation; compile_kernels hides it too
        warnings.simplefilter("ignore", NumbaPendingDeprecationWarning)
        from numba.pycc import CC

    def fail(self):
        raise CompileError("command 'cc' failed: No such file or directory")

    monkeypatch.setenv("RGBD_RBF_CACHE", str(tmp_path))
    monkeypatch.setattr(CC, "compile", fail)
    with pytest.raises(BuildError, match=r"is a C compiler installed.*No such file"):
        _compiled.compile_kernels()
    assert main(["compile", "-q"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "rgbd-rbf: error: compiling kernels failed" in err
    assert not (tmp_path / "kernels").exists() or not list((tmp_path / "kernels").iterdir())


def test_without_pycc_the_error_names_the_extra(monkeypatch, tmp_path):
    monkeypatch.setenv("RGBD_RBF_CACHE", str(tmp_path))
    monkeypatch.setitem(sys.modules, "numba.pycc", None)
    with pytest.raises(MissingExtraError, match=r"rgbd-rbf\[compile\]"):
        _compiled.compile_kernels()


@pytest.fixture
def would_build(monkeypatch, tmp_path):
    """A process that ran kernels without a module, on a machine that can build: Popen spied."""
    from rgbd_rbf._runtime import autocompile as _autocompile

    started: list[list[str]] = []
    monkeypatch.setenv("RGBD_RBF_CACHE", str(tmp_path))
    monkeypatch.setenv("RGBD_RBF_KERNELS", "auto")
    monkeypatch.setattr(_compiled, "ran_without_module", lambda: True)
    monkeypatch.setattr(_autocompile, "_can_build", lambda: True)
    monkeypatch.setattr(_autocompile.subprocess, "Popen", lambda argv, **_: started.append(argv))
    return started, tmp_path / "kernels" / _autocompile.LOCK_FILE


def test_a_background_build_starts_once_and_holds_a_lock(would_build):
    from rgbd_rbf._runtime.autocompile import build_in_background

    started, lock = would_build
    assert build_in_background() is True and lock.is_file()
    assert started[0][-1] == str(lock) and "_build" in started[0][2]
    assert build_in_background() is False and len(started) == 1  # the lock is held


def test_a_stale_lock_is_taken_over(would_build):
    import os

    from rgbd_rbf._runtime.autocompile import build_in_background

    started, lock = would_build
    lock.parent.mkdir(parents=True)
    lock.write_text("12345\n")
    os.utime(lock, (0, 0))  # left by a build killed long ago
    assert build_in_background() is True and len(started) == 1
    assert lock.read_text().strip() == str(os.getpid())


@pytest.mark.parametrize("mode", ["manual", "jit"])
def test_no_background_build_unless_the_mode_is_auto(would_build, monkeypatch, mode):
    from rgbd_rbf._runtime.autocompile import build_in_background

    started, lock = would_build
    monkeypatch.setenv("RGBD_RBF_KERNELS", mode)
    assert build_in_background() is False and started == [] and not lock.exists()


def test_a_failed_background_build_leaves_its_line_for_compile_check(monkeypatch, tmp_path, capsys):
    from rgbd_rbf._runtime import autocompile as _autocompile

    def fail(**_):
        raise BuildError("compiling kernels failed (is a C compiler installed?): no cc")

    monkeypatch.setenv("RGBD_RBF_CACHE", str(tmp_path))
    monkeypatch.setattr(_compiled, "compile_kernels", fail)
    monkeypatch.setattr(_autocompile.os, "nice", lambda n: 0)
    lock = tmp_path / "kernels" / _autocompile.LOCK_FILE
    lock.parent.mkdir(parents=True)
    lock.write_text("1\n")
    _autocompile._build(str(lock))
    assert not lock.exists()
    assert main(["compile", "--check"]) == 1
    out = capsys.readouterr().out
    assert "the last automatic build failed" in out and "no cc" in out


def test_compiling_keeps_other_installations_modules_up_to_a_few(tmp_path):
    import importlib.machinery
    import os

    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    folder = tmp_path / "kernels"
    folder.mkdir()
    target = folder / f"_rgbd_rbf_kernels_{'f' * 20}{suffix}"
    others = []
    for i in range(10):  # ten other keys, the higher i the newer
        path = folder / f"_rgbd_rbf_kernels_{i:020d}{suffix}"
        path.write_bytes(b"x")
        path.with_name(path.name.split(".", 1)[0] + ".digest").write_text("d\n")
        os.utime(path, (1000 + i, 1000 + i))
        others.append(path)
    target.write_bytes(b"new")
    _compiled_build._prune(target)
    kept = sorted(p.name for p in folder.glob(f"*{suffix}"))
    assert kept == sorted([target.name, *(p.name for p in others[3:])])  # the 7 newest others
    assert len(list(folder.glob("*.digest"))) == 7  # removed with their modules


def _double(values):  # a kernel of this file, for numba's cache
    return values * 2.0


def test_a_cache_that_cannot_be_written_costs_only_the_saving(monkeypatch, tmp_path):
    """A full disk while numba saves a kernel's machine code: the call still answers."""
    import errno
    import os

    import numba
    from numba.core import caching

    def full(*_args):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(caching.IndexDataCacheFile, "save", full)
    kernel = _compiled._jit(_compiled._Kernel(_double, (), True))
    assert kernel(np.arange(3.0)).tolist() == [0.0, 2.0, 4.0]
    assert [p for p in tmp_path.rglob("*") if p.is_file()] == []  # nothing half-written
