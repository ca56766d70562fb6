"""Model files rewritten as an older format would hold them (for the classify tests)."""

import json
from pathlib import Path

import numpy as np


def as_format(path: Path, out: Path, version: int, drop=lambda name: False) -> Path:
    """Write ``path``'s arrays to ``out`` with the header's ``format_version`` set to ``version``.

    ``drop(name)`` true leaves that array out (an entry the older format did not have).
    """
    with np.load(path) as npz:
        arrays = {name: npz[name] for name in npz.files if not drop(name)}
    header = json.loads(arrays["header"].tobytes())
    header["format_version"] = version
    arrays["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    np.savez(out, **arrays)
    return out
