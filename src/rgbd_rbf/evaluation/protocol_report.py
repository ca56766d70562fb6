"""The shift protocol's report: its result dict (``benchmarks/shift_protocol.py``) as Markdown.

`protocol_markdown` renders the tables a person reads from the JSON the benchmark writes;
`rgbd_rbf.plots.plot_rejection_curves` draws its leave-one-class-out curves.
"""

from __future__ import annotations

from typing import Any

from rgbd_rbf.evaluation.protocol import KNOWN_FLOOR

__all__ = ["protocol_markdown"]


def _pct(v: float | None) -> str:
    return "–" if v is None else f"{100 * v:.1f}"


def _num(v: float | None) -> str:
    return "–" if v is None else f"{v:.2f}"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def protocol_markdown(result: dict[str, Any]) -> str:
    """Render the shift protocol's result (its JSON, as a dict) as Markdown.

    Examples
    --------
    >>> f = {"coverage": 1.0, "mean_labels": 1.0, "singleton_correct": 1.0, "empty": 0.0,
    ...      "top1": 1.0, "known_emptied": 0.0, "known_wrong": 0.0, "per_class": {}}
    >>> s = {"m": {"mean": f, "worst_rotation": ["r", 1.0], "worst_class": ["a", "r", 1.0],
    ...            "max_known_wrong": 0.0}}
    >>> text = protocol_markdown({"preset": "p", "command": "c", "seconds": 1.0,
    ...                           "summary": s, "rotations": {}})
    >>> text.splitlines()[0]
    '# Shift protocol — preset `p`'
    """
    preset = result["preset"]
    lines = [
        f"# Shift protocol — preset `{preset}`",
        "",
        f"Command: `{result['command']}` ({result['seconds']:.0f} s)"
        + (f", commit `{result['commit']}`" if result.get("commit") else "")
        + ". Protocol: the docstring of `benchmarks/shift_protocol.py`; the preset and the "
        "baselines' transforms were chosen on the training sides' inner folds "
        "(`benchmarks/select_robust.py`, `benchmarks/select_robust2.py`, then "
        "`benchmarks/select_robust3.py`). Every figure "
        "is a TEST figure (test sides of the rotations; earlier runs of this protocol saw "
        "them too, no choice read them). Percentages.",
        "",
        "## All methods, every rotation (test objects of known classes)",
        "",
    ]
    rows = []
    for m, s in result["summary"].items():
        mean, wr, wc = s["mean"], s["worst_rotation"], s["worst_class"]
        rows.append([
            m, _pct(mean["coverage"]), _num(mean["mean_labels"]), _pct(mean["singleton_correct"]),
            _pct(mean.get("known_emptied")), _pct(mean.get("known_wrong")),
            _pct(s.get("max_known_wrong")), _pct(mean["top1"]), f"{wr[0]} ({_pct(wr[1])})",
            f"{wc[0]} @ {wc[1]} ({_pct(wc[2])})",
        ])  # fmt: skip
    head = ["method", "mean coverage", "mean labels", "mean singleton-correct",
            "mean known emptied", "mean known wrong non-empty", "worst known wrong non-empty",
            "mean top-1", "worst rotation (coverage)", "worst class (coverage)"]  # fmt: skip
    lines += _table(head, rows)
    if result["rotations"]:
        lines += _rotation_lines(result, preset) + _per_class_lines(result, f"rbf {preset}")
        lines += _cascade_lines(result) + _rejection_lines(result, preset)
        lines += _instance_lines(result) + _other_lines(result)
    return "\n".join(lines) + "\n"


def _rotation_lines(result: dict[str, Any], preset: str) -> list[str]:
    lines = ["", f"## Per rotation: `rbf {preset}` beside the best baseline of each kind", ""]
    rows = []
    for name, rot in result["rotations"].items():
        methods = rot["methods"]
        f = methods[f"rbf {preset}"]
        tops = [v["top1"] for k, v in methods.items() if "top-1" in k]
        equal = methods.get("SVM conformal @ equal labels", {})
        rows.append([
            name, str(rot["n_train"]), str(rot["n_test"]), _pct(f["coverage"]),
            _num(f["mean_labels"]), _pct(f["known_emptied"]), _pct(f["known_wrong"]),
            _pct(f["top1"]), _pct(max(tops) if tops else None),
            f"{_pct(equal.get('coverage'))} / {_num(equal.get('mean_labels'))}",
            f"{f['worst_class'][0]} {_pct(f['worst_class'][1])}",
        ])  # fmt: skip
    head = ["rotation", "n train", "n test", "coverage", "mean labels", "known emptied",
            "known wrong non-empty", "top-1", "best baseline top-1",
            "SVM conformal @ equal labels: coverage / labels", "worst class"]  # fmt: skip
    return lines + _table(head, rows)


def _per_class_lines(result: dict[str, Any], method: str) -> list[str]:
    names = list(result["rotations"])
    per = {r: result["rotations"][r]["methods"][method]["per_class"] for r in names}
    classes = sorted({c for p in per.values() for c in p})
    rows = [[c, *(_pct(per[r].get(c, {}).get("coverage")) for r in names)] for c in classes]
    return ["", f"## Coverage per class: `{method}`", "", *_table(["class", *names], rows)]


def _cascade_lines(result: dict[str, Any]) -> list[str]:
    rows = []
    for name, rot in result["rotations"].items():
        c = rot.get("cascade")
        if not c:
            continue
        worst_c = min(c["cascade_per_class"].items(), key=lambda kv: kv[1])
        worst_e = min(c["exact_per_class"].items(), key=lambda kv: kv[1])
        t = c["seconds"]
        rows.append([
            name, str(c["n"]), _pct(c["cascade_top1"]), f"{worst_c[0]} {_pct(worst_c[1])}",
            _pct(c["exact_top1"]), f"{worst_e[0]} {_pct(worst_e[1])}",
            f"{1e6 * t['sets'] / max(c['n'], 1):.1f}", f"{1e6 * t['cascade'] / max(c['n'], 1):.1f}",
            f"{1e6 * t['exact_stage'] / max(c['n'], 1):.1f}",
        ])  # fmt: skip
    if not rows:
        return []
    head = ["rotation", "n", "cascade top-1", "cascade worst class", "exact stage top-1",
            "exact stage worst class", "µs/object sets", "µs/object cascade (sets + exact)",
            "µs/object exact stage alone"]  # fmt: skip
    title = "## The cascade: sets, then the nearest exemplar among their labels"
    return ["", title, "", *_table(head, rows)]


_LOCO_META = ("per_class_unknown_empty", "default_threshold", "new_instances")


def _rejection_lines(result: dict[str, Any], preset: str) -> list[str]:
    key = f"best_at_known_{KNOWN_FLOOR}"
    lines = [
        "",
        "## Leave-one-class-out rejection (pooled over the hidden classes of each rotation)",
        "",
        f"At the default threshold (the sets as they are) for `rbf {preset}`: the hidden "
        "class's objects given the empty set, the known objects covered, the known objects "
        f"given a wrong non-empty set. *best at known ≥ {KNOWN_FLOOR}*: the most unknown "
        f"objects rejected on the TEST curve while known coverage stays ≥ {KNOWN_FLOOR} "
        "(read off the test side: a frontier, not a default).",
        "",
    ]
    rows = []
    for name, rot in result["rotations"].items():
        d = rot["loco"].get("default_threshold", {})
        # the preset first, then every other method the record holds (baselines included)
        others = [m for m in rot["loco"] if m not in _LOCO_META and m != f"rbf {preset}"]
        methods = (f"rbf {preset}", *others)
        for method in methods:
            r = rot["loco"][method]
            best = r[key]
            b = "unreachable" if best is None else _pct(best["unknown_rejected"])
            default = (f"{_pct(d.get('unknown_empty'))} / {_pct(d.get('hit'))} / "
                       f"{_pct(d.get('wrong'))}") if method == methods[0] else ""  # fmt: skip
            rows.append([name, method, _pct(r["unknown_empty"]), _pct(r["known_coverage"]),
                         default, _num(r["auroc"]), b])  # fmt: skip
    head = ["rotation", "method", "unknown → empty set", "known coverage",
            "default threshold: unknown rejected / known covered / known wrong", "AUROC",
            f"best at known ≥ {KNOWN_FLOOR}: unknown rejected"]  # fmt: skip
    lines += _table(head, rows)
    names = list(result["rotations"])
    per = {r: result["rotations"][r]["loco"]["per_class_unknown_empty"] for r in names}
    classes = sorted({c for p in per.values() for c in p})
    rows = [[c, *(_pct(per[r].get(c, {}).get(f"rbf {preset}")) for r in names)] for c in classes]
    lines += ["", f"Empty-set rate of each hidden class, `rbf {preset}`:", ""]
    return lines + _table(["hidden class", *names], rows)


def _instance_lines(result: dict[str, Any]) -> list[str]:
    rows = [
        [name, r["object"], r.get("method", "rbf"), str(r["n"]), _pct(r["coverage"]),
         _pct(r.get("wrong_singletons")), _pct(r["empty"]), _num(r["mean_labels"])]
        for name, rot in result["rotations"].items() for r in rot["loio"]
    ]  # fmt: skip
    head = ["rotation", "new physical object(s)", "method", "n", "coverage",
            "wrong singletons", "empty", "mean labels"]  # fmt: skip
    title = "## Leave-one-instance-out (objects never seen in training; coverage of their class)"
    return ["", title, "", *_table(head, rows)]


def _other_lines(result: dict[str, Any]) -> list[str]:
    rows = []
    for name, rot in result["rotations"].items():
        o = rot["other"]
        s, c, u = o["stacked boxes (box)"], o["occluded (no class given)"], o["unknown categories"]
        rows.append([
            name, f"{s['n']}, {_pct(s['coverage'])}, {_num(s['mean_labels'])}",
            f"{c['n']}, {_pct(c['empty'])}, {_num(c['mean_labels'])}",
            f"{u['n']} ({', '.join(u['objects'])}), {_pct(u['empty'])}",
        ])  # fmt: skip
    head = ["rotation", "stacked boxes: n, coverage, labels",
            "occluded (no class): n, empty, labels", "unknown categories: n, empty"]  # fmt: skip
    return ["", "## Objects from other captures (each rotation's preset model)", "",
            *_table(head, rows)]  # fmt: skip
