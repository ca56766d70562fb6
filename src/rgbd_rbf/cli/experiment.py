"""``sweep`` and ``demo``: the paper's experiment (Fig. 10, Table IV, baselines)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from rgbd_rbf.errors import InputError

from . import _common as c
from ._paths import Output, PathRoles

#: the files `sweep` and `demo` write into their output folder (replaced when they exist)
EXPERIMENT_FILES = (
    "sweep.csv",
    "table_iv.md",
    "table_iv.csv",
    "table_iv.txt",
    "baselines.md",
    "experiment.json",
    "fig10_sigma_sweep.png",
)


def register(sub: Any) -> None:
    """Add the ``sweep`` and ``demo`` subcommands."""
    p = sub.add_parser("sweep", help="sigma sweep (Fig. 10), Table IV and baselines")
    p.add_argument("manifest", metavar="MANIFEST")
    p.add_argument(
        "-o", "--output", required=True, metavar="DIR",
        help=f"folder of the outputs: {', '.join(EXPERIMENT_FILES)} (replaced when they exist)",
    )  # fmt: skip
    p.add_argument("--train-split", default="train")
    p.add_argument("--test-split", default="test")
    p.add_argument("--coef-min", type=c.bounded("coef"), default=0.2)
    p.add_argument("--coef-max", type=c.bounded("coef"), default=8.0)
    p.add_argument("--coef-num", type=c.bounded("coef_num", int), default=25)
    c.add_feature_options(p)
    p.set_defaults(func=cmd_sweep, paths=PathRoles(inputs=("manifest",), outputs=_outputs))

    p = sub.add_parser("demo", help="the shipped real sample, end to end")
    p.add_argument(
        "--output", default="demo-output", metavar="DIR",
        help="folder of the outputs (default demo-output; files in it are replaced)",
    )  # fmt: skip
    p.set_defaults(func=cmd_demo, paths=PathRoles(outputs=_outputs))


def _outputs(args: argparse.Namespace) -> list[Output]:
    """Return the output folder and the experiment's files in it (`rgbd_rbf.cli._paths`)."""
    out = Path(args.output)
    option = "--output" if args.command == "demo" else "-o/--output"
    return [Output(out, option, "dir"), *(Output(out / name, option) for name in EXPERIMENT_FILES)]


def _experiment(train: Any, test: Any, out: Path, coefficients: Any, args: Any) -> None:
    """Run the experiment on one split, write its files under ``out`` and print the tables."""
    from rgbd_rbf.datasets import calibration_groups
    from rgbd_rbf.evaluation.experiment import run_experiment
    from rgbd_rbf.plots import plot_sigma_sweep

    try:
        result = run_experiment(
            train.X,
            train.y,
            test.X,
            test.y,
            coefficients=coefficients,
            groups=calibration_groups(train.objects, train.views),
            progress=c.progress(args),
        )
    except InputError as err:  # a split too small for the experiment: name where it came from
        manifest = getattr(args, "manifest", None)
        if manifest is None or str(err).startswith(str(manifest)):
            raise
        raise InputError(f"{manifest}: split {args.train_split!r}: {err}") from err
    texts = (
        result.sweep.to_csv(),
        result.table.to_markdown(),
        result.table.to_csv(),
        result.table.to_text(),
        result.baselines_text(),
        result.to_json(),
    )
    for name, text in zip(EXPERIMENT_FILES, texts, strict=False):  # the figure is the last
        c.write_text(out / name, text)
    c.save_figure(plot_sigma_sweep(result.sweep), out / EXPERIMENT_FILES[-1])
    print(result.table.to_text())
    print(result.baselines_text())


def cmd_sweep(args: argparse.Namespace) -> int:
    """``sweep MANIFEST -o DIR``: Fig. 10 CSV/PNG, Table IV and the baselines."""
    from rgbd_rbf.evaluation import default_coefficients

    table = c.features(args, args.manifest)
    train = c.select(table, args.train_split, args.manifest)
    test = c.select(table, args.test_split, args.manifest)
    coefs = default_coefficients(args.coef_min, args.coef_max, args.coef_num)
    _experiment(train, test, Path(args.output), coefs, args)
    print(f"written to {args.output}")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """``demo [--output DIR]``: the shipped real sample, end to end."""
    from rgbd_rbf.datasets import load_sample_manifest
    from rgbd_rbf.datasets.cache import compute_features
    from rgbd_rbf.models.fitting import fit_table

    out = Path(args.output)
    table = compute_features(load_sample_manifest(), cache=False, progress=c.progress(args))
    train, test = table.select("train"), table.select("test")
    models = {"robust preset (the default)": fit_table(train, preset="robust"),
              "the paper's classifier": fit_table(train, preset="paper")}  # fmt: skip
    _demo_scene_outputs(next(iter(models.values())), out)
    _print_test_reports(models, test)
    _demo_experiment(train, test, out, args)
    return 0


def _demo_experiment(train: Any, test: Any, out: Path, args: argparse.Namespace) -> None:
    """Run the paper's experiment (Table IV, Fig. 10) on the sample: files and tables."""
    from rgbd_rbf.evaluation import default_coefficients

    print("\nthe paper's experiment (Table IV, Fig. 10) on the sample:")
    _experiment(train, test, out, default_coefficients(num=13), args)
    print(f"written to {out}")


def _demo_scene_outputs(model: Any, out: Path) -> None:
    """Recognize the sample's desk frame; write its overlay and print its label sets."""
    from rgbd_rbf.datasets import sample_path
    from rgbd_rbf.recognition.pipeline import recognize, segment

    scene_path, frame = _demo_scene(sample_path())
    found = recognize(frame, model)
    # the overlay names what is recognized: background regions are grey, empty sets unnamed
    named = [o for o in found if o.label_set]
    texts = {o.region: f"{o.region}: {c.sets_text(o.label_set)}" for o in named}
    background = {o.region: o.background for o in found if not o.is_object}
    c.write_scene(segment(frame), out / scene_path.name.split(".")[0], texts, background)
    print(
        f"scene {scene_path.name}: {len(found)} regions, {len(background)} background "
        f"(not classified), {len(found) - len(background) - len(named)} rejected (empty set), "
        f"overlay in {out}"
    )
    for o in named:
        print(f"  region {texts[o.region]}")


def _print_test_reports(models: dict[str, Any], test: Any) -> None:
    """Print the set metrics of each model on the test split."""
    from rgbd_rbf.evaluation import report_text, set_metrics

    for name, clf in models.items():
        print(f"\ntest split, {name}:")
        print(report_text(set_metrics(clf.predict_set(test.X), test.y, clf.classes_)))


def _demo_scene(root: Path) -> tuple[Path, Any]:
    """Return the sample scene: an organized PCD if shipped, else a UW desk depth+colour pair."""
    from rgbd_rbf.io import read_frame, read_pcd

    for path in sorted(root.rglob("*.pcd")):
        cloud = read_pcd(path)
        if cloud.is_organized:
            return path, cloud
    for depth in sorted(root.rglob("*_depth.png")):
        color = depth.with_name(depth.name.replace("_depth.png", ".png"))
        if color.is_file():
            return depth, read_frame(depth, color, "uw", depth_encoding="mm")
    raise InputError(f"{root}: the shipped sample holds no scene frame")
