"""Run the rgbd-rbf fuzz targets: coverage-guided with atheris, or a quick mutation smoke.

Usage (from the repository root)::

    # coverage-guided, 1,000,000 inputs per reader (needs `pip install -e .[fuzz]`)
    python fuzz/run.py pcd --inputs 1000000
    python fuzz/run.py all --inputs 1000000          # every reader, one after the other

    # seeded random mutations without coverage feedback (no atheris needed)
    python fuzz/run.py all --smoke --inputs 2000 --seed 0

Atheris runs with libFuzzer's ``-timeout=1`` (an input that runs longer than a second is a
crash) and ``-rss_limit_mb`` (default 1024: an allocation driven by a lying header shows as an
out-of-memory crash). Crashing inputs are written to ``fuzz/crashes/<target>/``; the corpus
grows in ``fuzz/corpus/<target>/`` (both ignored by git; seeds are rebuilt from real files).
"""

from __future__ import annotations

import argparse
import importlib.util
import resource
import subprocess
import sys
import time
import traceback
from pathlib import Path
from types import ModuleType

import numpy as np

HERE = Path(__file__).resolve().parent


def _package() -> ModuleType:
    """Return the ``fuzz`` package: imported by ``python -m fuzz.run``, else by its path.

    ``python fuzz/run.py`` runs this file as a script; the package it belongs to is loaded
    from this folder under its own name, without touching ``sys.path``.
    """
    if "fuzz" in sys.modules:
        return sys.modules["fuzz"]
    spec = importlib.util.spec_from_file_location(
        "fuzz", HERE / "__init__.py", submodule_search_locations=[str(HERE)]
    )
    assert spec is not None and spec.loader is not None
    package = importlib.util.module_from_spec(spec)
    sys.modules["fuzz"] = package
    spec.loader.exec_module(package)
    return package


_package()
from fuzz import targets  # noqa: E402


def smoke(
    name: str, n_inputs: int, seed: int = 0, extra: bool = False, keep_going: bool = False
) -> dict[str, float]:
    """Call target ``name`` on its seeds and ``n_inputs`` seeded mutations; raise on a crash.

    With ``keep_going``, distinct crashes (exception type and raising line) are written to
    ``fuzz/crashes/<name>/`` and printed instead. Returns ``{"inputs", "seconds", "slowest"}``.
    """
    seen: set[tuple[str, str]] = set()
    target = targets.TARGETS[name]()
    seeds = target.seeds(extra)
    rng = np.random.default_rng(seed)
    slowest, start = 0.0, time.perf_counter()
    inputs = list(seeds)
    for i in range(len(seeds) + n_inputs):
        data = (
            inputs[i]
            if i < len(seeds)
            else targets.mutate(seeds[int(rng.integers(0, len(seeds)))], rng, seeds)
        )
        t0 = time.perf_counter()
        try:
            target.one_input(data)
        except BaseException as err:
            if keep_going:
                _record(name, data, err, seen)
                continue
            raise AssertionError(
                f"fuzz target {name!r} crashed on input {i} ({len(data)} bytes, "
                f"first 80: {data[:80]!r}): {type(err).__name__}: {err}"
            ) from err
        slowest = max(slowest, time.perf_counter() - t0)
    return {"inputs": len(seeds) + n_inputs, "seconds": time.perf_counter() - start,
            "slowest": slowest}  # fmt: skip


_INSTRUMENTED = (
    "rgbd_rbf.io", "rgbd_rbf.datasets.manifest", "rgbd_rbf.datasets.cache",
    "rgbd_rbf.models.persistence", "rgbd_rbf.models._header",
    "plyfile", "PIL", "rosbags",
    "numpy.lib.format", "zipfile", "json", "csv",
)  # fmt: skip


# The bag targets: only rgbd-rbf's modules are instrumented (rosbags, sqlite3's Python side and
# the image decoders run as they are), so coverage counts paths of our own code and rosbags runs
# at full speed; its pure code generation is memoized (targets.speed_up_rosbags). Measured
# uninstrumented on this machine: ~15 seed bags/s and ~110 mutated bags/s before, ~110 and
# ~700 after memoizing.
_BAG_TARGETS = ("bag", "bag-mcap", "bag-db3")
_BAG_INSTRUMENTED = ("rgbd_rbf.io",)
# libFuzzer flags of the bag targets: a new message type costs rosbags ~0.1 s of code
# generation, more on a loaded machine; inputs above max_len are not generated (the seeds
# are 8-18 kB)
_BAG_FLAGS = ("-timeout=5", "-max_len=24000")


def _record(name: str, data: bytes, err: BaseException, seen: set[tuple[str, str]]) -> None:
    frame = traceback.extract_tb(err.__traceback__)[-1]
    key = (type(err).__name__, f"{frame.filename}:{frame.lineno}")
    if key in seen:
        return
    seen.add(key)
    folder = HERE / "crashes" / name
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / f"smoke-{len(seen):03d}"
    out.write_bytes(data)
    print(f"CRASH {name} {key[0]} at {key[1]}: {str(err)[:150]} -> {out}", flush=True)


def _atheris(name: str, n_inputs: int, rss_limit_mb: int, extra_args: list[str]) -> None:
    import atheris

    # coverage of our readers and the pure-Python parsers under them (numba code is left
    # alone: rewritten bytecode would not compile)
    bag = name in _BAG_TARGETS
    instrumented: tuple[str, ...] = _BAG_INSTRUMENTED if bag else _INSTRUMENTED
    if name == "rosbags-msgdef":  # rosbags' grammars and code generators are what is examined
        instrumented = ("rosbags.typesys", "rosbags.serde")
    with atheris.instrument_imports(include=[*instrumented]):
        for module in instrumented:
            __import__(module)
    if bag:
        targets.speed_up_rosbags()
    target = targets.TARGETS[name]()
    corpus = HERE / "corpus" / name
    crashes = HERE / "crashes" / name
    corpus.mkdir(parents=True, exist_ok=True)
    crashes.mkdir(parents=True, exist_ok=True)
    for i, data in enumerate(target.seeds(True)):
        (corpus / f"seed-{i:03d}").write_bytes(data)
    one_input = target.one_input

    def test_one_input(data: bytes) -> None:
        one_input(data)

    argv = [sys.argv[0], str(corpus), f"-runs={n_inputs}", "-timeout=1",
            f"-rss_limit_mb={rss_limit_mb}", f"-artifact_prefix={crashes}/",
            "-max_len=200000", "-print_final_stats=1",
            *(_BAG_FLAGS if bag else ()),
            *(("-timeout=5", "-max_len=4096") if name == "rosbags-msgdef" else ()),
            *extra_args]  # fmt: skip
    atheris.Setup(argv, test_one_input)
    atheris.Fuzz()


def main() -> None:
    """Parse the command line and run the chosen targets."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("target", choices=[*targets.TARGETS, "all"])
    parser.add_argument("--inputs", type=int, default=1_000_000)
    parser.add_argument("--smoke", action="store_true", help="random mutations, no atheris")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--keep-going", action="store_true",
        help="record crashes and go on (smoke: every distinct one; atheris: the next chunk)",
    )  # fmt: skip
    parser.add_argument(
        "--max-seconds", type=float, default=None,
        help="atheris: start no chunk after this many seconds, and stop a chunk at them",
    )  # fmt: skip
    parser.add_argument("--rss-limit-mb", type=int, default=1024)
    parser.add_argument("--chunk", type=int, default=20_000, help="inputs per child process")
    parser.add_argument("--in-process", action="store_true", help=argparse.SUPPRESS)
    args, extra = parser.parse_known_args()
    names = list(targets.TARGETS) if args.target == "all" else [args.target]
    if args.smoke:
        for name in names:
            stats = smoke(name, args.inputs, args.seed, True, args.keep_going)
            rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
            print(f"{name}: {stats['inputs']} inputs in {stats['seconds']:.1f} s, slowest "
                  f"{stats['slowest'] * 1e3:.1f} ms, max RSS {rss:.0f} MB")  # fmt: skip
        return
    if args.in_process:
        try:
            _atheris(names[0], args.inputs, args.rss_limit_mb, extra)
        except ImportError:
            traceback.print_exc()
            sys.exit("atheris is not installed: pip install -e '.[fuzz]' (or use --smoke)")
    for name in names:
        rc = _chunked(name, args.inputs, args.chunk, args.rss_limit_mb, extra,
                      args.max_seconds, args.keep_going)  # fmt: skip
        if rc != 0:
            sys.exit(f"{name}: crash, see fuzz/crashes/{name}/")


def _chunked(
    name: str,
    n_inputs: int,
    chunk: int,
    rss_limit_mb: int,
    extra: list[str],
    max_seconds: float | None = None,
    keep_going: bool = False,
) -> int:
    """Run ``n_inputs`` in child processes of ``chunk`` inputs each, sharing the corpus.

    libFuzzer exits the process at the end of a run, and atheris' comparison tracing keeps
    the numpy arrays compared (``raw == 0``) alive, ~14 kB per input of the UW reader: fresh
    processes keep the resident set far under ``-rss_limit_mb``. ``max_seconds`` bounds the
    whole run (wall clock, libFuzzer's ``-max_total_time`` for the last chunk); with
    ``keep_going`` a crashing chunk is counted as a whole and the next one starts (its input
    is in ``fuzz/crashes/<name>/``; the chunk's log says how many inputs it ran).
    """
    done, crashes, start = 0, 0, time.monotonic()
    while done < n_inputs:
        runs = min(chunk, n_inputs - done)
        limit = []
        if max_seconds is not None:
            left = int(max_seconds - (time.monotonic() - start))
            if left < 10:
                break
            limit = [f"-max_total_time={left}"]
        cmd = [sys.executable, __file__, name, f"--inputs={runs}", "--in-process",
               f"--rss-limit-mb={rss_limit_mb}", f"-seed={done + 1}", *limit, *extra]  # fmt: skip
        rc = subprocess.call(cmd)
        if rc != 0 and not keep_going:
            return rc
        crashes += rc != 0
        done += runs
        print(f"{name}: {done} of {n_inputs} inputs scheduled, {crashes} crashing chunks, "
              f"{time.monotonic() - start:.0f} s", flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    main()
