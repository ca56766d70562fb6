"""One-input fuzz targets for every rgbd-rbf reader, and their seed corpora.

Each target is a function ``one_input(data: bytes) -> None`` that writes ``data`` to a file (in
a private scratch folder, on ``/dev/shm`` when it exists) and calls a reader on it. The target
lets through only what the project documents: :class:`rgbd_rbf.errors.RGBDRBFError` (the
``FileFormatError`` / ``ModelFileError`` / ``InputError`` family) and ``FileNotFoundError``.
Anything else escapes and is a crash — atheris (``fuzz/run.py``) and the smoke test
(``tests/reliability/test_fuzz_smoke.py``) both call these same functions.

Seeds are built from the real files shipped in ``tests/data`` (always) and, for the long runs,
from ``../shared/data`` (``extra=True``): small real files as they are, and crops / point
subsets of large real captures rewritten in every encoding the reader accepts, so that the
fuzzer starts from every code path while keeping inputs small (fast executions).
"""
