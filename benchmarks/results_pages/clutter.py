"""Segmentation in clutter and containers."""

from __future__ import annotations

from .core import Node, Row, count, derived, fig, paragraphs, pct, table, text

CLUTTER_METHODS = (
    ("depth-gap", "depth gap"),
    ("convexity", "default (convexity)"),
    ("pcl-lccp", "PCL supervoxels + LCCP"),
)


def _matched(cell: Node) -> str:
    return f"{pct(cell['rate_80'], 0)} ({count(cell['matched_80'])} of {count(cell['objects'])})"


def _failures(kinds: Node) -> str:
    return ", ".join(f"{text(kind)} {count(n)}" for kind, n in kinds.items()) or "none"


def render_clutter(data: Node) -> str:
    rotations = list(data["rotations"].items())
    heads = [f"rotation {text(key)}: report side" for key, _ in rotations]
    rows, failures = [], []
    for kind, _ in rotations[0][1]["kinds"].items():
        cells = [rotation["kinds"][kind.value] for _, rotation in rotations]
        for method, name in CLUTTER_METHODS:
            if any(cell.get(method) is None for cell in cells):
                continue
            worst = derived("min", (cell[method]["rate_80"] for cell in cells))
            rows.append([text(kind), name, *(_matched(c[method]) for c in cells), pct(worst, 0)])
        failures.append([text(kind), *(_failures(c["convexity_failures"]) for c in cells)])
    chosen = [
        [f"rotation {text(key)}", ", ".join(f"`{text(k)}` {fig(v, None)}"
                                            for k, v in rotation["convexity_options"].items())]
        for key, rotation in rotations
    ]  # fmt: skip
    speed = data["speed"]
    return paragraphs(
        *([_clutter_default(data["containers"])] if data.get("containers") else []),
        "Every mOSD frame (boxes, stacked boxes, occluded objects, cylinders, mixed and complex "
        "scenes) falls in one of two halves, both holding mixed and complex scenes; each "
        "rotation tunes every method on one half by the rule in `benchmarks/bench_clutter.py` "
        "and reports on the other. Share of the ground-truth objects whose best region reaches "
        "the benchmark's match (IoU of four fifths or more; the convexity rows are the "
        "defaults of that run, before the container join was turned on: the join's figures on "
        "the same report sides are the container rule's, below):",
        table(["scene kind", "method", *heads, "worst"], rows),
        "Objects the default misses, by failure kind (merge: its best region holds another "
        "object too; split: two or more regions hold a tenth of it each; other: one region, "
        "too small or too large):",
        table(["scene kind", *heads], failures),
        "The options each rotation chose on its tuning half (the package defaults are the "
        "first rotation's):",
        table(["rotation", "options"], chosen),
        f"CPU time per frame on one core, median over the first rotation's report frames "
        f"(load average {fig(speed['load_average'], 1)}): supports "
        f"{fig(speed['supports_ms'], 1)} ms + regions {fig(speed['regions_ms'], 1)} ms; the "
        f"depth gap {fig(speed['depth_gap_ms'], 1)} ms; PCL supervoxels + LCCP "
        f"{fig(speed['lccp_ms'], 1)} ms on the same points (ours over PCL's, both with our "
        f"supports: {fig(speed['ratio_with_supports'], 2)}×; regions alone: "
        f"{fig(speed['ratio_without_supports'], 2)}×).",
        *([_container_rule(data["containers_third"])] if data.get("containers_third") else []),
        *([_container_rule(data["containers"])] if data.get("containers") else []),
    )


def _clutter_default(containers: Node) -> str:
    """The default segmentation on each rotation's report side (the container rule's run)."""
    rotations = list(containers["rotations"].items())
    heads = [f"rotation {text(key)}: report side" for key, _ in rotations]
    rows = []
    for kind, _ in rotations[0][1]["report"].items():
        cells = [rotation["report"][kind.value] for _, rotation in rotations]
        for method, name in CLUTTER_METHODS:
            worst = derived("min", (cell[method]["rate_80"] for cell in cells))
            rows.append([text(kind), name, *(_matched(c[method]) for c in cells), pct(worst, 0)])
    return paragraphs(
        "### The default segmentation on the unseen half of each rotation",
        "Convexity with its container join (each rotation at its own choice of the container "
        "rule below; the package's default before the part join, whose figures with the join "
        "are in [the part join](#the-part-join-a-handle-joins-its-mug)) beside the depth gap "
        "and PCL supervoxels + LCCP, each tuned on the other half: share of the ground-truth "
        "objects whose best region reaches an IoU of four fifths or more.",
        table(["scene kind", "method", *heads, "worst"], rows),
        "### How the stages were tuned",
    )


def render_containers(data: Node) -> str:
    desk, off = data["desk_mug"], data["desk_mug_off"]
    rows = [
        [f"YCB {text(frame)}", text(obj), count(n),
         count(data["ycb_off"][frame.value]["pieces"][obj.value])]
        for frame, entry in data["ycb"].items()
        for obj, n in entry["pieces"].items()
    ]  # fmt: skip
    heads = ["frame", "object", "regions (default)", "regions (container join off)"]
    return paragraphs(
        f"The UW desk mug is one region in {count(desk['one_region'])} of "
        f"{count(desk['frames'])} desk frames with the default segmentation (its container "
        "join chosen by the container rule under [segmentation in clutter]"
        f"(#segmentation-in-clutter)), in {count(off['one_region'])} with the join off. "
        "Regions per container or multi-part object on the YCB frames "
        "(boxes drawn by hand, see `benchmarks/bench_containers.py` and "
        "[the overlays](segmentation.md)):",
        table(heads, rows),
    )


def _point(point: Node) -> str:
    return ", ".join(f"`{text(k)}` {fig(v, None)}" for k, v in point.items())


def _container_rule(rule: Node) -> str:
    rows = []
    for key, rotation in rule["rotations"].items():
        stage = list(rotation["stage"])
        off, best = stage[0], min(stage[1:], key=lambda r: (-r["matched_80"].value,
                                                           -r["mean_best_iou"].value))  # fmt: skip
        lost = ", ".join(
            f"{text(kind)} {count(off['per_kind'][kind.value])} → {count(n)}"
            for kind, n in best["per_kind"].items()
            if n.value < off["per_kind"][kind.value].value
        )
        clean = [r for r in stage[1:] if r["admissible"].value]
        listed = "; ".join(_point(r["point"]) for r in clean) or "none"
        if len(clean) > 3:  # the count, and the best of them
            top = min(clean, key=lambda r: (-r["matched_80"].value, -r["mean_best_iou"].value))
            listed = (
                f"more than three; the best: {_point(top['point'])} ({count(top['matched_80'])})"
            )
        rows.append([
            f"rotation {text(key)}", count(off["matched_80"]), count(best["matched_80"]),
            lost or "none", listed,
            "off" if rotation["choice"]["container_depth"].value == 0 else "on",
        ])  # fmt: skip
    heads = ["rotation", "off", "best point", "lost at the best point",
             "points without a loss", "chosen"]  # fmt: skip
    version = rule["version"].value if rule.get("version") is not None else None
    parts = [
        "The fourth version of the container rule, on the same tuning halves (per rotation: "
        "the join off, the third version's choice with the bend test, and without it):"
        if version == 4 else
        "The container join (a region seen over another's rim joins it: a mug's inside) was "
        "put to the container rule of `benchmarks/bench_clutter.py`: each rotation may turn "
        "it on only at a grid point that loses no object at an IoU of four fifths on any scene "
        "kind of its tuning half. Tuning-half objects matched with it off and at its best grid "
        "point, what that point loses, and the points of the grid that lose nothing:",
        table(heads, rows),
    ]  # fmt: skip
    if version is not None:  # the versions with a report side
        report = [
            [f"rotation {text(key)}", text(kind),
             *(f"{count(m[k]['matched_80'])}/{count(m[k]['objects'])}"
               for k in ("convexity-before", "convexity"))]
            for key, rotation in rule["rotations"].items()
            for kind, m in rotation["report"].items()
        ]  # fmt: skip
        lead = (
            "Its third version recorded its choice only (the package default stayed off). "
            if version == 3 else
            "Its fourth version puts the bend test (`container_bend`, "
            f"{fig(rule['bend'], None)}: seen from above the support, the rim's region bows "
            "towards the camera and the inside away from it) on the third version's choice "
            "of each rotation, and both rotations chose the join with it: the package "
            "defaults are the first rotation's choice. "
        )  # fmt: skip
        parts += [
            lead + "Each rotation's choice on its report side (the other half), objects at an "
            "IoU of four fifths, the join off and at the choice:",
            table(["rotation", "scene kind", "join off", "join at the choice"], report),
        ]
    return paragraphs(*parts)


PART_METHODS = (
    ("depth-gap", "depth gap"),
    ("convexity-off", "convexity, part join off"),
    ("convexity", "default (convexity, part join at the choice)"),
    ("pcl-lccp", "PCL supervoxels + LCCP"),
)


def render_parts(data: Node) -> str:
    rotations = list(data["rotations"].items())
    tuning = []
    for key, rotation in rotations:
        stage = list(rotation["stage"])
        off = stage[0]
        chosen = next(r for r in stage if r["point"].value == rotation["choice"].value)
        tuning.append([
            f"rotation {text(key)}", count(off["matched_80"]), count(chosen["matched_80"]),
            f"{count(off['desk_one_region'])} → {count(chosen['desk_one_region'])} of "
            f"{count(chosen['desk_frames'])}",
            _point(rotation["choice"]),
        ])  # fmt: skip
    heads = [f"rotation {text(key)}: report side" for key, _ in rotations]
    rows = []
    for kind, _ in rotations[0][1]["report"]["per_kind"].items():
        cells = [rotation["report"]["per_kind"][kind.value] for _, rotation in rotations]
        for method, name in PART_METHODS:
            if any(cell.get(method) is None for cell in cells):
                continue
            worst = derived("min", (cell[method]["rate_80"] for cell in cells))
            rows.append([text(kind), name, *(_matched(c[method]) for c in cells), pct(worst, 0)])
    desk = [
        [f"rotation {text(key)}", count(mug["frames"]), count(mug["one_region_off"]),
         count(mug["one_region"])]
        for key, mug in ((key, r["report"]["desk_mug"]) for key, r in rotations)
    ]  # fmt: skip
    first = f"rotation {rotations[0][0].value}"
    ycb = [
        [f"YCB {text(frame)}", text(obj), count(n),
         count(data["ycb"][first][frame.value]["pieces"][obj.value])]
        for frame, entry in data["ycb"]["off"].items()
        for obj, n in entry["pieces"].items()
    ]  # fmt: skip
    outcome = (
        "Both rotations chose the join, so the package default is the first rotation's choice."
        if data["both_on"].value else "The rotations did not both choose the join: it stays off."
    )  # fmt: skip
    return paragraphs(
        "A small region that touches one region only (its points close to that region's), "
        "floats above the support and lies within that region's height joins it "
        "(`segment_convex`'s `part_share`, `part_lift`, `part_rise`): a mug's handle, a piece "
        "of its inside. The part rule of `benchmarks/bench_clutter.py` (`--parts`, committed "
        "before its run) puts its grid on the two rotations of the mOSD halves above, each "
        "with its own earlier choices, and on the desk mug's frames in two blocks; a point is "
        "allowed when it loses no object at an IoU of four fifths on any scene kind of the "
        "tuning half; the most tuning objects win, then the most desk frames with the mug in "
        f"one region. {outcome} The tuning sides:",
        table(
            [
                "rotation",
                "mOSD objects, off",
                "at the choice",
                "desk mug in one region",
                "choice",
            ],
            tuning,
        ),
        "Each rotation's report side (the other half), share of the ground-truth objects whose "
        "best region reaches an IoU of four fifths or more:",
        table(["scene kind", "method", *heads, "worst"], rows),
        "The desk mug on each rotation's report frames, and the YCB objects with boxes drawn by "
        "hand (no rotation tunes on them), regions per object, the join off and at the package "
        "default:",
        table(["rotation", "desk frames", "mug in one region, off", "with the join"], desk),
        table(["frame", "object", "regions, join off", "regions, default"], ycb),
    )


def headline_parts(data: Node) -> list[Row]:
    # the default segmentation now ends with the part join: its report sides are the default's
    rotations = [rotation["report"]["per_kind"] for _, rotation in data["rotations"].items()]
    kinds = [kind.value for kind, _ in rotations[0].items() if kind.value != "all"]
    worst = derived("min", (r[k]["convexity"]["rate_80"] for r in rotations for k in kinds))
    every = derived("min", (r["all"]["convexity"]["rate_80"] for r in rotations))
    lccp = derived("min", (r["all"]["pcl-lccp"]["rate_80"] for r in rotations))
    return [
        Row(
            "Segmentation in clutter (mOSD, unseen half of each rotation, the default with its "
            "container and part joins), objects matched",
            f"{pct(every, 0)} of all objects on the worse rotation (PCL LCCP {pct(lccp, 0)})",
            f"worst scene kind {pct(worst, 0)}",
        )
    ]
