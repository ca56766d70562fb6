"""How many rows of each label a manifest puts in each split (``rgbd-rbf manifest`` prints it)."""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable

from .manifest import ManifestRow

__all__ = ["format_split_counts", "split_counts"]


def split_counts(rows: Iterable[ManifestRow]) -> dict[str, Counter[str]]:
    """Rows per label and split: ``{label: Counter({split: n})}`` (``""`` = no split).

    Examples
    --------
    >>> from pathlib import Path
    >>> rows = [ManifestRow(Path("a.pcd"), "cup", split="train")] * 2
    >>> split_counts(rows)["cup"]["train"]
    2
    """
    out: dict[str, Counter[str]] = {}
    for row in rows:
        out.setdefault(row.label, Counter())[row.split] += 1
    return dict(sorted(out.items()))


def format_split_counts(rows: Iterable[ManifestRow]) -> str:
    """Format a plain-text table of rows per label and split (the CLI prints it).

    Examples
    --------
    >>> from pathlib import Path
    >>> rows = [ManifestRow(Path("a.pcd"), "cup", split="train")]
    >>> print(format_split_counts(rows))
    label  train  test  none  total
    cup        1     0     0      1
    all        1     0     0      1
    """
    counts = split_counts(rows)
    total: Counter[str] = Counter()
    for c in counts.values():
        total.update(c)
    width = max([5, *(len(k) for k in counts)])
    lines = [f"{'label':<{width}}  train  test  none  total"]
    for label, c in [*counts.items(), ("all", total)]:
        other = sum(n for s, n in c.items() if s not in ("train", "test"))
        lines.append(
            f"{label:<{width}}  {c['train']:>5}  {c['test']:>4}  {other:>4}  {sum(c.values()):>5}"
        )
    return "\n".join(lines)
