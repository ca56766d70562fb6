"""The segmented shift protocol's report (``benchmarks/shift_protocol_segmented.py``)."""

from __future__ import annotations

from typing import Any

__all__ = ["segmented_markdown"]

CONDITION_SHORT = {"ground-truth": "GT", "segmented": "seg", "gt-train, seg-test": "GT→seg"}


def _pct(v: float | None) -> str:
    return "–" if v is None else f"{100 * v:.1f}"


def _num(v: float | None) -> str:
    return "–" if v is None else f"{v:.2f}"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def segmented_markdown(result: dict[str, Any]) -> str:
    """Render the segmented protocol's result (its JSON, as a dict) as Markdown.

    Examples
    --------
    >>> import json, pathlib, rgbd_rbf
    >>> repo = pathlib.Path(rgbd_rbf.__file__).parents[2]  # a source checkout
    >>> result = json.loads((repo / "benchmarks/shift_protocol_segmented.json").read_text())
    >>> segmented_markdown(result).splitlines()[0]
    '# Recognition on segmented regions — shift protocol rotations'
    """
    preset = f"rbf {result['preset']}"
    lines = [
        "# Recognition on segmented regions — shift protocol rotations",
        "",
        f"Command: `{result['command']}` ({result['seconds']:.0f} s), run at commit "
        f"`{result['commit']}`; the default segmentation's code last changed at "
        f"`{result.get('segmentation_commit', result['commit'])}`. Rule and definitions: the "
        "script's docstring (committed before its first run; nothing tuned). Test sides, "
        "looked at once.",
        "",
        "Objects = ground-truth objects of a trained class on the test side; on segmented test "
        "sides a **missed** object (no region at IoU ≥ 0.5) counts as not covered and wrong. "
        "Labels = mean set size over objects that have a region. Background = regions of the "
        "test side's mOSD frames that match no object (unknowns: rejected = empty set).",
        "",
        "## Segmentation of the mOSD frames (default `rgbd_rbf.segment`)",
        "",
    ]
    rows = [
        [
            k,
            str(c["frames"]),
            str(c["objects"]),
            str(c["matched"]),
            str(c["missed"]),
            str(c["background"]),
            _num(c["mean_match_iou"]),
        ]
        for k, c in result["segmentation"].items()
    ]
    lines += _table(
        ["frames", "n", "objects", "matched (IoU ≥ 0.5)", "missed", "background regions",
         "mean IoU of matches"],
        rows,
    )  # fmt: skip
    lines += ["", "## Every method, mean over the 6 rotations", ""]
    rows = []
    for condition, block in result["conditions"].items():
        for method, s in block["summary"].items():
            rows.append(
                [
                    method,
                    CONDITION_SHORT[condition],
                    _pct(s["coverage"]),
                    _num(s["mean_labels"]),
                    _pct(s["singleton_correct"]),
                    _pct(s["top1"]),
                    _pct(s["mosd_coverage"]),
                    _pct(s["mosd_top1"]),
                    f"{s['worst_rotation'][0]} {_pct(s['worst_rotation'][1])}",
                    f"{s['worst_class'][0]} ({s['worst_class'][1]}) {_pct(s['worst_class'][2])}",
                    str(s["missed"]),
                    f"{s['background_n']}: {_pct(s['background_rejected'])}",
                ]
            )
    rows.sort(key=lambda r: (r[0], list(CONDITION_SHORT.values()).index(r[1])))
    lines += _table(
        ["method", "regions", "coverage %", "labels", "singleton-correct %", "top-1 %",
         "mOSD coverage %", "mOSD top-1 %", "worst rotation", "worst class", "missed (6 rot.)",
         "background regions: rejected %"],
        rows,
    )  # fmt: skip
    lines += ["", f"## `{preset}` per rotation", ""]
    lines += _rotation_lines(result, preset)
    lines += ["", f"## `{preset}` per class (coverage %, GT / seg / GT→seg)", ""]
    lines += _class_lines(result, preset)
    lines += ["", "## mOSD top-1 per rotation (%, GT / seg / GT→seg)", ""]
    lines += _mosd_top1_lines(result)
    lines += [
        "",
        f"## Objects from other captures, `{preset}` of each rotation (GT / seg)",
        "",
        "mOSD learn 17–24 (stacked boxes, class box) and 25–32 (occluded, no class); on "
        "segmented regions missed boxes count as not covered.",
        "",
    ]
    lines += _other_lines(result)
    return "\n".join(lines) + "\n"


def _rotation_lines(result: dict[str, Any], preset: str) -> list[str]:
    conditions = result["conditions"]
    names = list(conditions["ground-truth"]["rotations"])
    rows = []
    for name in names:
        f = {c: conditions[c]["rotations"][name]["methods"][preset] for c in conditions}
        rows.append(
            [
                name,
                " / ".join(_pct(f[c]["coverage"]) for c in f),
                " / ".join(_num(f[c]["mean_labels"]) for c in f),
                " / ".join(_pct(f[c]["top1"]) for c in f),
                " / ".join(_pct(f[c]["mosd"]["coverage"]) for c in f),
                " / ".join(_pct(f[c]["mosd"]["top1"]) for c in f),
                f"{f['segmented']['mosd']['missed']} of {f['segmented']['mosd']['n']}",
                f"{f['segmented']['background']['n']}: "
                + " / ".join(
                    _pct(f[c]["background"]["rejected"]) for c in f if c != "ground-truth"
                ),
            ]
        )
    return _table(
        ["rotation", "coverage % (GT / seg / GT→seg)", "labels", "top-1 %", "mOSD coverage %",
         "mOSD top-1 %", "missed (mOSD objects)", "background: rejected % (seg / GT→seg)"],
        rows,
    )  # fmt: skip


def _class_lines(result: dict[str, Any], preset: str) -> list[str]:
    conditions = result["conditions"]
    names = list(conditions["ground-truth"]["rotations"])
    classes = sorted(
        {
            c
            for r in conditions["ground-truth"]["rotations"].values()
            for c in r["methods"][preset]["per_class"]
        }
    )
    rows = []
    for cls in classes:
        cells = [cls]
        for name in names:
            parts = []
            for condition in conditions:
                per = conditions[condition]["rotations"][name]["methods"][preset]["per_class"]
                parts.append(_pct(per[cls]["coverage"]) if cls in per else "–")
            cells.append(" / ".join(parts))
        rows.append(cells)
    return _table(["class", *names], rows)


def _mosd_top1_lines(result: dict[str, Any]) -> list[str]:
    conditions = result["conditions"]
    names = list(conditions["ground-truth"]["rotations"])
    methods = list(conditions["ground-truth"]["rotations"][names[0]]["methods"])
    rows = []
    for method in methods:
        if method.split()[-1] != "top-1" and not method.startswith("rbf"):
            continue
        cells = [method]
        for name in names:
            cells.append(
                " / ".join(
                    _pct(conditions[c]["rotations"][name]["methods"][method]["mosd"]["top1"])
                    for c in conditions
                )
            )
        rows.append(cells)
    return _table(["method", *names], rows)


def _other_lines(result: dict[str, Any]) -> list[str]:
    other = result["other_captures"]
    names = list(other["ground-truth"])
    rows = []
    for name in names:
        gt, seg = other["ground-truth"][name], other["segmented"][name]
        rows.append(
            [
                name,
                f"{_pct(gt['stacked boxes']['coverage'])} / "
                f"{_pct(seg['stacked boxes']['coverage'])}",
                f"{gt['stacked boxes']['found']} / {seg['stacked boxes']['found']} of "
                f"{seg['stacked boxes']['n']}",
                f"{_num(gt['stacked boxes']['mean_labels'])} / "
                f"{_num(seg['stacked boxes']['mean_labels'])}",
                f"{_pct(gt['occluded objects (no class)']['empty'])} / "
                f"{_pct(seg['occluded objects (no class)']['empty'])}",
                f"{seg['background regions']['n']}: {_pct(seg['background regions']['rejected'])}",
            ]
        )
    return _table(
        ["rotation", "stacked boxes coverage %", "boxes with a region", "labels",
         "occluded objects empty %", "seg background regions: rejected %"],
        rows,
    )  # fmt: skip
