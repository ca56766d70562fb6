"""Compiled bridge scan of `_occlusion` (private): one pass along every row or column.

The same tests as `_occlusion._row_bridges` (the whole-array numpy version, its reference),
in the same float64 arithmetic and order, so the two find the same bridges.
"""

from __future__ import annotations

import numpy as np

from rgbd_rbf._runtime.kernels import kernel

__all__ = ["line_bridges"]


@kernel(
    "i4[::1], f4[:, ::1], f4[:, ::1], b1[::1], i8, i8, i8, i8, i8, f8, f8, f8, i4[::1], i4[::1]"
)
def line_bridges(
    labels: np.ndarray,
    xyz: np.ndarray,
    normals: np.ndarray,
    has: np.ndarray,
    n_lines: int,
    length: int,
    line_stride: int,
    step: int,
    reach: int,
    cos_tol: float,
    sin_tol: float,
    in_front: float,
    out_a: np.ndarray,
    out_b: np.ndarray,
) -> int:
    """Write the (A, B) labels of every bridge into ``out_a``/``out_b``; return how many.

    Pixel ``j`` of line ``i`` is flat index ``i * line_stride + j * step`` (rows: stride W,
    step 1; columns: stride 1, step W). ``labels``, ``has`` are flat (H * W,), ``xyz`` and
    ``normals`` (H * W, 3); ``out_*`` hold at least one slot per run.
    """
    found = 0
    stride = np.uint64(step)  # unsigned reads: numba corrects every signed index
    for i in range(n_lines):
        base = i * line_stride
        # the last three runs A, C, B (label 0: none yet), first and last positions
        la = lc = lb = 0
        sa = ea = sc = ec = sb = eb = 0
        j = 0
        at = np.uint64(base)  # the flat index of pixel j
        while j < length:
            lab = labels[at]
            # runs (of no region or of one) are crossed eight pixels at a time where they
            # last: most of a line
            if lab == 0 and j + 8 < length and _same_ahead(labels, at, stride, 0):
                j += 8
                at += np.uint64(8) * stride
                continue
            if lab == 0:
                j += 1
                at += stride
                continue
            start = j
            while j + 8 < length and _same_ahead(labels, at, stride, lab):
                j += 8
                at += np.uint64(8) * stride
            while j + 1 < length and labels[at + stride] == lab:
                j += 1
                at += stride
            la, sa, ea = lc, sc, ec
            lc, sc, ec = lb, sb, eb
            lb, sb, eb = lab, start, j
            j += 1
            at += stride
            if la == 0 or lc == 0 or la == lb or la == lc or lb == lc:  # noqa: SIM109 (plain ints for numba)
                continue
            if _bridge(
                labels, xyz, normals, has, base, step, reach, la, sa, ea, lc, lb, sb, eb,
                cos_tol, sin_tol, in_front,
            ):  # fmt: skip
                out_a[found] = la
                out_b[found] = lb
                found += 1
    return found


@kernel()
def _same_ahead(labels: np.ndarray, at: np.uint64, stride: np.uint64, lab: int) -> bool:
    """Whether the eight pixels after flat ``at`` along the line (``stride`` apart) hold ``lab``."""
    d = 0
    for k in range(1, 9):
        d |= labels[at + np.uint64(k) * stride] ^ lab
    return d == 0


@kernel()
def _bridge(
    labels: np.ndarray,
    xyz: np.ndarray,
    normals: np.ndarray,
    has: np.ndarray,
    base: int,
    step: int,
    reach: int,
    la: int,
    sa: int,
    ea: int,
    lc: int,
    lb: int,
    sb: int,
    eb: int,
    cos_tol: float,
    sin_tol: float,
    in_front: float,
) -> bool:
    """Return whether runs A (sa..ea), C, B (sb..eb) form a bridge (`_occlusion`'s tests)."""
    lo, hi = max(sa, ea - reach), min(eb, sb + reach)  # the patches lie within these
    pa = ea
    while pa >= lo and not has[base + pa * step]:
        pa -= 1
    if pa < lo:
        return False
    pb = sb
    while pb <= hi and not has[base + pb * step]:
        pb += 1
    if pb > hi:
        return False
    ia, ib = base + pa * step, base + pb * step
    dot = np.float64(normals[ia, 0]) * np.float64(normals[ib, 0])
    dot += np.float64(normals[ia, 1]) * np.float64(normals[ib, 1])
    dot += np.float64(normals[ia, 2]) * np.float64(normals[ib, 2])
    if not dot >= cos_tol:
        return False
    s0 = np.float64(xyz[ib, 0]) - np.float64(xyz[ia, 0])
    s1 = np.float64(xyz[ib, 1]) - np.float64(xyz[ia, 1])
    s2 = np.float64(xyz[ib, 2]) - np.float64(xyz[ia, 2])
    dist = np.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    for p in (ia, ib):
        along = np.float64(normals[p, 0]) * s0
        along += np.float64(normals[p, 1]) * s1
        along += np.float64(normals[p, 2]) * s2
        if not abs(along) <= sin_tol * dist:
            return False
    za = np.float64(xyz[base + ea * step, 2])
    zb = np.float64(xyz[base + sb * step, 2])
    if not (za > 0 and zb > 0):
        return False
    n = sb - ea - 1
    filled = 0
    for o in range(n):
        q = base + (ea + 1 + o) * step
        if labels[q] != lc:
            continue
        filled += 1
        t = (o + 1) / (n + 1)
        behind = 1.0 / ((1 - t) / za + t / zb)
        if not np.float64(xyz[q, 2]) < behind - in_front:
            return False
    return 2 * filled >= n
