"""The ``rgbd-rbf`` command (also ``python -m rgbd_rbf``).

Each subcommand parses its arguments and calls one library function; this module only reads
and writes files around them. User mistakes (a missing file, a bad option, a corrupt model)
end with one line ``rgbd-rbf: error: <file>: <problem>`` on stderr and exit code 2.

Examples
--------
>>> main(["--version"]) == 0  # doctest: +ELLIPSIS
rgbd-rbf ...
True
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from rgbd_rbf._version import __version__
from rgbd_rbf.errors import RGBDRBFError

__all__ = ["build_parser", "main"]

PROG = "rgbd-rbf"
LAYOUT_CHOICES = ("mosd", "uw-objects", "uw-pcd", "uw-scenes-v1", "all")


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block), exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{PROG}: error: {message} (see '{self.prog} --help')\n")


# ---------------------------------------------------------------------------------------------
# small helpers


def _progress(args: argparse.Namespace) -> bool:
    return not args.quiet and sys.stderr.isatty()


def _settings(args: argparse.Namespace) -> Any:
    from rgbd_rbf.datasets.cache import DEFAULT_SETTINGS, PAPER_SETTINGS

    return PAPER_SETTINGS if getattr(args, "paper_features", False) else DEFAULT_SETTINGS


def _features(args: argparse.Namespace, manifest: str) -> Any:
    from rgbd_rbf.datasets.cache import compute_features

    table = compute_features(
        manifest,
        settings=_settings(args),
        cache=not args.no_cache,
        progress=_progress(args),
        strict=args.strict,
    )
    if table.report.problems:
        print(
            f"{PROG}: {manifest}: {len(table.report.problems)} row(s) skipped "
            f"(use --strict to stop at the first)",
            file=sys.stderr,
        )
    return table


def _select(table: Any, split: str | None, manifest: str) -> Any:
    from rgbd_rbf.errors import InputError

    chosen = table.select(split)
    if len(chosen) == 0:
        raise InputError(f"{manifest}: no object in split {split!r}")
    return chosen


def _write_text(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def _save_figure(fig: Any, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


@contextmanager
def _about(path: Path) -> Iterator[None]:
    """Prefix an input error with the file it is about (``<file>: <problem>``)."""
    from rgbd_rbf.errors import InputError

    try:
        yield
    except InputError as err:
        if str(err).startswith(str(path)):
            raise
        raise InputError(f"{path}: {err}") from err


def _sets_text(labels: Sequence[str]) -> str:
    return "{" + ", ".join(labels) + "}"


# ---------------------------------------------------------------------------------------------
# frames and objects


def _intrinsics(spec: str | None) -> Any:
    from rgbd_rbf.datasets.manifest import ManifestRow
    from rgbd_rbf.datasets.samples import row_intrinsics

    return row_intrinsics(ManifestRow(Path("frame"), "", intrinsics=spec or ""))


def _read_frame(path: Path, args: argparse.Namespace) -> Any:
    """Read a PCD/PLY organized cloud, or depth (+ colour) images with intrinsics."""
    from rgbd_rbf.io import read_pcd, read_ply, read_rgbd

    suffix = path.suffix.lower()
    if suffix == ".pcd":
        return read_pcd(path)
    if suffix == ".ply":
        return read_ply(path)
    color = getattr(args, "color", None)
    return read_rgbd(
        path,
        color,
        intrinsics=_intrinsics(getattr(args, "intrinsics", None)),
        depth_encoding=getattr(args, "depth_encoding", "mm"),
    )


def _write_scene(scene: Any, stem: Path, texts: dict[int, str] | None = None) -> list[Path]:
    """Write ``<stem>.labels.png`` (uint16), ``<stem>.regions.json``, ``<stem>.overlay.png``."""
    from PIL import Image

    from rgbd_rbf.plots import overlay_regions
    from rgbd_rbf.segmentation import region_indices

    stem.parent.mkdir(parents=True, exist_ok=True)
    labels_png = stem.with_name(stem.name + ".labels.png")
    Image.fromarray(scene.labels.astype(np.uint16)).save(labels_png)
    regions = []
    width = scene.labels.shape[1]
    for k, idx in enumerate(region_indices(scene.labels), start=1):
        rows, cols = np.divmod(idx, width)
        pts = scene.xyz.reshape(-1, 3)[idx]
        regions.append(
            {
                "label": k,
                "n_pixels": int(idx.size),
                "box": [int(rows.min()), int(cols.min()), int(rows.max()) + 1, int(cols.max()) + 1],
                "centroid_m": [float(v) for v in np.nanmean(pts, axis=0)],
                **({"labels_text": texts[k]} if texts and k in texts else {}),
            }
        )
    regions_json = stem.with_name(stem.name + ".regions.json")
    meta = {"n_regions": scene.n_regions, "plane_removed": scene.plane_inliers is not None}
    _write_text(regions_json, json.dumps({**meta, "regions": regions}, indent=2) + "\n")
    overlay_png = stem.with_name(stem.name + ".overlay.png")
    Image.fromarray(overlay_regions(scene.rgb, scene.labels, texts)).save(overlay_png)
    return [labels_png, regions_json, overlay_png]


def _object_points(path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """Points and colours when ``path`` holds one object (cloud or UW crop), else None."""
    from rgbd_rbf.datasets.manifest import ManifestRow
    from rgbd_rbf.datasets.samples import load_object

    if path.name.endswith("_crop.png"):
        return load_object(ManifestRow(path, ""))
    if path.suffix.lower() in (".pcd", ".ply"):
        from rgbd_rbf.io import read_pcd, read_ply

        cloud = (read_pcd if path.suffix.lower() == ".pcd" else read_ply)(path)
        if not cloud.is_organized:
            return load_object(ManifestRow(path, ""))
    return None


# ---------------------------------------------------------------------------------------------
# subcommands


def cmd_segment(args: argparse.Namespace) -> int:
    """``segment FRAME... -o DIR``: label image, regions JSON and overlay per frame."""
    from rgbd_rbf.pipeline import segment

    out = Path(args.output)
    for name in args.frames:
        path = Path(name)
        with _about(path):
            scene = segment(_read_frame(path, args), **_segment_options(args))
        stem = path.name.split(".")[0]
        for written in _write_scene(scene, out / stem):
            print(written)
    return 0


def _segment_options(args: argparse.Namespace) -> dict[str, Any]:
    """Segmentation options given on the command line (the library defaults otherwise)."""
    opts: dict[str, Any] = {"remove_plane": not args.keep_plane}
    if args.max_gap is not None:
        opts["max_gap"] = args.max_gap
    if args.min_size is not None:
        opts["min_size"] = args.min_size
    return opts


def cmd_manifest(args: argparse.Namespace) -> int:
    """``manifest DIR --layout … -o manifest.csv``."""
    from rgbd_rbf.datasets.layouts import format_split_counts, write_manifest_for_layout

    rows = write_manifest_for_layout(
        args.root, args.layout, args.output, split_rule=args.split_rule, seed=args.seed
    )
    print(f"{args.output}: {len(rows)} objects")
    print(format_split_counts(rows), end="")
    return 0


def cmd_features(args: argparse.Namespace) -> int:
    """``features MANIFEST -o FILE``: CSV, or ``.npz`` with X and the per-object columns."""
    table = _features(args, args.manifest)
    out = Path(args.output)
    if out.suffix.lower() == ".npz":
        out.parent.mkdir(parents=True, exist_ok=True)
        np.savez(
            out,
            X=table.X,
            labels=table.labels,
            objects=table.objects,
            views=table.views,
            splits=table.splits,
            paths=table.paths,
        )
    else:
        table.save(out)
    print(f"{out}: {len(table)} signatures")
    return 0


def _fit(X: np.ndarray, y: np.ndarray, sigma_coef: float) -> Any:
    from rgbd_rbf.classify import RBFSetClassifier

    return RBFSetClassifier(sigma_coef=sigma_coef).fit(X, y)


def cmd_train(args: argparse.Namespace) -> int:
    """``train MANIFEST -o MODEL``: fit on one split and save the model file."""
    from rgbd_rbf.persistence import save_model

    table = _select(_features(args, args.manifest), args.split, args.manifest)
    model = _fit(table.X, table.y, args.sigma_coef)
    save_model(model, args.output)
    classes = ", ".join(map(str, model.classes_))
    print(f"{args.output}: {len(table)} objects, classes {classes}")
    return 0


def cmd_classify(args: argparse.Namespace) -> int:
    """``classify MODEL INPUT...``: objects directly, frames segmented first."""
    from rgbd_rbf.persistence import load_model

    model = load_model(args.model)
    results = []
    for name in args.inputs:
        path = Path(name)
        with _about(path):
            results.append(_classify_one(model, path, args))
    _print_classified(results, args.json)
    return 0


def _classify_one(model: Any, path: Path, args: argparse.Namespace) -> dict[str, Any]:
    """Classify one object file directly, or segment one frame and classify its regions."""
    from rgbd_rbf.features import compute_signature
    from rgbd_rbf.pipeline import recognize

    s = _settings(args)
    obj = _object_points(path)
    if obj is not None:
        sig = compute_signature(*obj, units=s.units, colour=s.colour)[None, :]
        labels = [str(c) for c in np.asarray(model.classes_)[model.predict_set(sig)[0]]]
        return {"input": str(path), "kind": "object", "labels": labels}
    frame = _read_frame(path, args)
    found = recognize(frame, model, units=s.units, colour=s.colour, **_segment_options(args))
    return {"input": str(path), "kind": "frame", "objects": [o.to_dict() for o in found]}


def _print_classified(results: list[dict[str, Any]], as_json: bool) -> None:
    if as_json:
        print(json.dumps({"results": results}))
        return
    for r in results:
        if r["kind"] == "object":
            print(f"{r['input']}: {_sets_text(r['labels'])}")
        else:
            print(f"{r['input']}: {len(r['objects'])} region(s)")
            for o in r["objects"]:
                print(f"  region {o['region']} ({o['n_points']} px): {_sets_text(o['labels'])}")


def evaluate_table(model: Any, table: Any) -> Any:
    """Set metrics of ``model`` on a feature table (``SetReport``)."""
    from rgbd_rbf.evaluation import set_metrics

    return set_metrics(model.predict_set(table.X), table.y, model.classes_)


def cmd_evaluate(args: argparse.Namespace) -> int:
    """``evaluate MODEL MANIFEST [--split test] [--json]``."""
    from rgbd_rbf.persistence import load_model

    model = load_model(args.model)
    table = _select(_features(args, args.manifest), args.split, args.manifest)
    report = evaluate_table(model, table)
    params = {
        "model": str(args.model),
        "manifest": str(args.manifest),
        "split": args.split,
        "features": vars(_settings(args)),
        **_model_parameters(model),
    }
    if args.json:
        print(json.dumps({**report.to_dict(), "parameters": params}))
    else:
        print(_report_text(report))
    return 0


def _model_parameters(model: Any) -> dict[str, Any]:
    params = {k: v for k, v in model.get_params().items() if _jsonable(v)}
    return {"classes": [str(c) for c in model.classes_], **params}


def _jsonable(value: Any) -> bool:
    try:
        json.dumps(value)
    except TypeError:
        return False
    return True


def _report_text(report: Any) -> str:
    def pct(v: float | None) -> str:
        return "-" if v is None else f"{100 * v:.1f}"

    lines = [
        f"{'class':<16}{'n':>6}{'correct':>9}{'multi':>7}{'empty':>7}{'cov %':>8}{'labels':>8}"
    ]
    groups = [*report.per_class.items(), ("OVERALL", report.overall)]
    for name, m in groups:
        ml = "-" if m.mean_labels is None else f"{m.mean_labels:.2f}"
        lines.append(
            f"{name:<16}{m.n:>6}{m.correct:>9}{m.multi_labelled:>7}{m.empty:>7}"
            f"{pct(m.coverage):>8}{ml:>8}"
        )
    u = report.unknown
    if u.n:
        lines.append(
            f"unknown labels: {u.n} objects, {u.empty} rejected (empty set), "
            f"{u.mean_labels:.2f} labels on average"
        )
    return "\n".join(lines)


def run_experiment(
    train: Any,
    test: Any,
    out: Path,
    *,
    coefficients: np.ndarray,
    progress: bool,
    groups: np.ndarray | None = None,
) -> dict[str, Any]:
    """Sweep, Table IV, Fig. 10 and the baselines on one split; write them under ``out``."""
    from rgbd_rbf.evaluation import compare_baselines, format_baselines, sigma_sweep, table_iv

    coefs = np.unique(np.r_[coefficients, 2.1])  # Table IV's 2nd configuration is always run
    sweep = sigma_sweep(train.X, train.y, test.X, test.y, coefs, progress=progress)
    first = sweep.nearest_coverage(0.6057)
    rep = {float(c): r for c, r in zip(sweep.coefficients, sweep.reports, strict=True)}
    table = table_iv((first, 2.1), (rep[first], rep[2.1]))
    rbf_cov = rep[2.1].overall.coverage or 0.0
    rows = compare_baselines(
        train.X, train.y, test.X, test.y, target_coverage=(rbf_cov, 0.9), groups=groups
    )
    _write_text(out / "sweep.csv", sweep.to_csv())
    _write_text(out / "table_iv.md", table.to_markdown())
    _write_text(out / "table_iv.csv", table.to_csv())
    _write_text(out / "table_iv.txt", table.to_text())
    _write_text(
        out / "baselines.md",
        f"RBF sets at coefficient 2.1: coverage "
        f"{100 * rbf_cov:.2f} %, {rep[2.1].overall.mean_labels:.2f} labels per object\n\n"
        + format_baselines(rows),
    )
    from rgbd_rbf.plots import plot_sigma_sweep

    _save_figure(plot_sigma_sweep(sweep), out / "fig10_sigma_sweep.png")
    summary = {
        "n_train": len(train),
        "n_test": len(test),
        "table_iv": {f"{c:g}": rep[c].to_dict() for c in (first, 2.1)},
        "sweep": sweep.rows(),
        "baselines": [r.to_dict() for r in rows],
    }
    _write_text(out / "experiment.json", json.dumps(summary, indent=1) + "\n")
    return {"sweep": sweep, "table": table, "baselines": rows, "coverage_2.1": rbf_cov}


def _calibration_groups(table: Any, block: int = 10) -> np.ndarray:
    """Conformal calibration groups: object, video and a block of ``block`` consecutive frames.

    Neighbouring frames are near-duplicates, so they go to the same side of the calibration
    split. Whole videos are not held out: with one instance per class and two training videos,
    that leaves one camera elevation to fit on and the calibration scores saturate (every
    class in every set).
    """
    out = []
    for obj, view in zip(table.objects, table.views, strict=True):
        video, _, frame = str(view).rpartition("_")
        blk = int(frame) // block if frame.isdigit() else frame
        out.append(f"{obj}/{video}/{blk}")
    return np.array(out)


def _print_experiment(result: dict[str, Any]) -> None:
    from rgbd_rbf.evaluation import format_baselines

    print(result["table"].to_text())
    print(format_baselines(result["baselines"]))


def cmd_sweep(args: argparse.Namespace) -> int:
    """``sweep MANIFEST -o DIR``: Fig. 10 CSV/PNG, Table IV and the baselines."""
    from rgbd_rbf.evaluation import default_coefficients

    table = _features(args, args.manifest)
    train = _select(table, args.train_split, args.manifest)
    test = _select(table, args.test_split, args.manifest)
    coefs = default_coefficients(args.coef_min, args.coef_max, args.coef_num)
    result = run_experiment(
        train,
        test,
        Path(args.output),
        coefficients=coefs,
        progress=_progress(args),
        groups=_calibration_groups(train),
    )
    _print_experiment(result)
    print(f"written to {args.output}")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """``demo [--output DIR]``: the shipped real sample, end to end."""
    from rgbd_rbf.datasets import load_sample_manifest, sample_path
    from rgbd_rbf.datasets.cache import compute_features
    from rgbd_rbf.evaluation import default_coefficients
    from rgbd_rbf.pipeline import recognize, segment

    out = Path(args.output)
    table = compute_features(load_sample_manifest(), cache=False, progress=_progress(args))
    train, test = table.select("train"), table.select("test")
    model = _fit(train.X, train.y, 2.1)
    scene_path, frame = _demo_scene(sample_path())
    found = recognize(frame, model)
    texts = {o.region: f"{o.region}: {_sets_text(o.label_set)}" for o in found}
    _write_scene(segment(frame), out / scene_path.name.split(".")[0], texts)  # same defaults
    named = [o for o in found if o.label_set]
    print(
        f"scene {scene_path.name}: {len(found)} regions, {len(found) - len(named)} rejected "
        f"(empty set), overlay in {out}"
    )
    for o in named:
        print(f"  region {texts[o.region]}")
    print()
    print(_report_text(evaluate_table(model, test)))
    print()
    result = run_experiment(
        train,
        test,
        out,
        coefficients=default_coefficients(num=13),
        progress=_progress(args),
        groups=_calibration_groups(train),
    )
    _print_experiment(result)
    print(f"written to {out}")
    return 0


def _demo_scene(root: Path) -> tuple[Path, Any]:
    """Return the sample scene: an organized PCD if shipped, else a UW desk depth+colour pair."""
    from rgbd_rbf.datasets.manifest import ManifestRow
    from rgbd_rbf.datasets.samples import row_intrinsics
    from rgbd_rbf.errors import InputError
    from rgbd_rbf.io import read_pcd, read_rgbd

    for path in sorted(root.rglob("*.pcd")):
        cloud = read_pcd(path)
        if cloud.is_organized:
            return path, cloud
    for depth in sorted(root.rglob("*_depth.png")):
        color = depth.with_name(depth.name.replace("_depth.png", ".png"))
        if color.is_file():
            k = row_intrinsics(ManifestRow(depth, "", intrinsics="uw"))
            return depth, read_rgbd(depth, color, intrinsics=k, depth_encoding="mm")
    raise InputError(f"{root}: the shipped sample holds no scene frame")


# ---------------------------------------------------------------------------------------------
# parser


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def _add_feature_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--paper-features",
        action="store_true",
        help="the paper's signature: no cleaning, millimetres, hue in degrees",
    )
    p.add_argument("--no-cache", action="store_true", help="do not read/write the signature cache")
    p.add_argument("--strict", action="store_true", help="stop at the first bad manifest row")


def _add_frame_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--color", help="colour image of a depth frame")
    p.add_argument("--intrinsics", help="preset (kinect_v1, uw) or a JSON file; default kinect_v1")
    p.add_argument("--depth-encoding", default="mm", help="depth PNG encoding (default mm)")
    p.add_argument("--max-gap", type=float, help="largest gap inside a region, metres")
    p.add_argument("--min-size", type=int, help="smallest region kept, pixels")
    p.add_argument("--keep-plane", action="store_true", help="do not remove the support plane")


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``rgbd-rbf`` (one subparser per subcommand)."""
    parser = _Parser(prog=PROG, description="Object recognition with RBF label sets (RGB-D).")
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("segment", help="segment frames into regions")
    p.add_argument("frames", nargs="+", metavar="FRAME")
    p.add_argument("-o", "--output", required=True, metavar="DIR")
    _add_frame_options(p)
    p.set_defaults(func=cmd_segment)

    p = sub.add_parser("manifest", help="write the manifest of a known data layout")
    p.add_argument("root", metavar="DIR")
    p.add_argument("--layout", required=True, choices=LAYOUT_CHOICES)
    p.add_argument("-o", "--output", required=True, metavar="MANIFEST")
    p.add_argument("--split-rule", default="default", choices=("default", "extrapolate", "random"))
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=cmd_manifest)

    p = sub.add_parser("features", help="signatures of a manifest (CSV or .npz)")
    p.add_argument("manifest", metavar="MANIFEST")
    p.add_argument("-o", "--output", required=True, metavar="FILE")
    _add_feature_options(p)
    p.set_defaults(func=cmd_features)

    p = sub.add_parser("train", help="train the RBF networks on a manifest split")
    p.add_argument("manifest", metavar="MANIFEST")
    p.add_argument("-o", "--output", required=True, metavar="MODEL")
    p.add_argument("--split", default="train")
    p.add_argument("--sigma-coef", type=float, default=2.1)
    _add_feature_options(p)
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("classify", help="label sets of objects or of the regions of frames")
    p.add_argument("model", metavar="MODEL")
    p.add_argument("inputs", nargs="+", metavar="INPUT")
    p.add_argument("--json", action="store_true")
    p.add_argument("--paper-features", action="store_true")
    _add_frame_options(p)
    p.set_defaults(func=cmd_classify)

    p = sub.add_parser("evaluate", help="set metrics of a model on a manifest split")
    p.add_argument("model", metavar="MODEL")
    p.add_argument("manifest", metavar="MANIFEST")
    p.add_argument("--split", default="test")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    _add_feature_options(p)
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("sweep", help="sigma sweep (Fig. 10), Table IV and baselines")
    p.add_argument("manifest", metavar="MANIFEST")
    p.add_argument("-o", "--output", required=True, metavar="DIR")
    p.add_argument("--train-split", default="train")
    p.add_argument("--test-split", default="test")
    p.add_argument("--coef-min", type=float, default=0.2)
    p.add_argument("--coef-max", type=float, default=8.0)
    p.add_argument("--coef-num", type=int, default=25)
    _add_feature_options(p)
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("demo", help="the shipped real sample, end to end")
    p.add_argument("--output", default="demo-output", metavar="DIR")
    p.set_defaults(func=cmd_demo)

    for action in sub.choices.values():
        _add_common(action)
    return parser


def _error_line(err: BaseException) -> str:
    if isinstance(err, OSError) and not isinstance(err, RGBDRBFError) and err.filename:
        return f"{err.filename}: {err.strerror or err}"
    return str(err)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``rgbd-rbf`` with ``argv`` (default ``sys.argv[1:]``); return the exit code.

    Examples
    --------
    >>> main(["manifest"])  # missing arguments: one line on stderr, exit code 2
    2
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:
        return int(exit_.code or 0)
    try:
        return int(args.func(args))
    except (RGBDRBFError, OSError, ValueError) as err:
        print(f"{PROG}: error: {_error_line(err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
