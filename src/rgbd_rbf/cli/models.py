"""``train`` and ``evaluate``: fit and save a model, measure its label sets."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from . import _common as c
from . import scale
from ._paths import Output, PathRoles


def register(sub: Any) -> None:
    """Add the ``train`` and ``evaluate`` subcommands."""
    p = sub.add_parser(
        "train", help="train the RBF networks on a manifest split", formatter_class=_PresetHelp
    )
    p.add_argument("manifest", metavar="MANIFEST")
    p.add_argument(
        "-o", "--output", required=True, metavar="MODEL",
        help="model file to write (replaced when it exists)",
    )  # fmt: skip
    p.add_argument("--split", default="train")
    p.add_argument(
        "--preset",
        choices=("robust", "paper", "robust-surface"),
        help="robust: calibrated sets that hold on new viewpoints (default; with --add, the "
        "model's own); paper: the paper's classifier, Table III's 2nd configuration; "
        "robust-surface: robust with five surface cues of each region's points (how its "
        "normals gather into faces or spread) as a further group",
    )
    p.add_argument(
        "--coverage",
        type=_coverage,
        metavar="FLOAT|none",
        help="target share of objects whose set holds the true label, calibrated on "
        "held-out videos/scenes (the robust preset uses {robust_coverage}; 'none': "
        "uncalibrated)",
    )
    p.add_argument(
        "--sigma-coef",
        type=c.bounded("sigma_coef"),
        help="sigma coefficient (default: the preset's, {sigma_coef})",
    )
    p.add_argument(
        "--add",
        metavar="MODEL",
        help="add the manifest's classes to this saved model; its other classes stay unchanged",
    )
    c.add_feature_options(p)
    scale.add_scale_options(p)
    p.set_defaults(
        func=cmd_train, paths=PathRoles(inputs=("manifest", "add"), outputs=_model_output)
    )

    p = sub.add_parser("evaluate", help="set metrics of a model on a manifest split")
    p.add_argument("model", metavar="MODEL")
    p.add_argument("manifest", metavar="MANIFEST")
    p.add_argument("--split", default="test")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument(
        "--fuse-views",
        type=c.bounded("fuse_views", int),
        default=1,
        metavar="K",
        help="fuse the label sets of K views of the same object (default 1: no fusion)",
    )
    p.add_argument(
        "--fusion-rule",
        default="intersection",
        choices=("intersection", "product", "mean", "min", "geometric"),
        help="how K views are fused (default intersection)",
    )
    p.add_argument(
        "--fallback",
        default="union",
        choices=("union", "majority", "best-score", "empty"),
        help="answer of the intersection when the views disagree (default union, chosen by "
        "benchmarks/select_preset.py)",
    )
    c.add_feature_options(p)
    p.set_defaults(func=cmd_evaluate, paths=PathRoles(inputs=("model", "manifest")))


def _model_output(args: argparse.Namespace) -> list[Output]:
    return [Output(Path(args.output), "-o/--output")]


class _PresetHelp(argparse.RawDescriptionHelpFormatter):
    """Help text with the presets' own values, read only when help is printed.

    (Importing the classifier costs seconds; a number written into the help by hand goes
    stale when a preset changes.)
    """

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = super()._get_help_string(action)
        if text is None or "{" not in text:
            return text
        from rgbd_rbf.classify import PRESETS, RBFSetClassifier

        robust = {**RBFSetClassifier().get_params(), **PRESETS["robust"]}
        return text.format(robust_coverage=robust["coverage"], sigma_coef=robust["sigma_coef"])


def _coverage(text: str) -> float | str:
    """``--coverage``: a share in (0, 1), or ``"none"`` (no calibration)."""
    if text.lower() == "none":
        return "none"
    value = float(text)
    if not 0.0 < value < 1.0:
        raise argparse.ArgumentTypeError(f"coverage must lie in (0, 1) or be 'none'; got {text}")
    return value


def cmd_train(args: argparse.Namespace) -> int:
    """``train MANIFEST -o MODEL`` (or ``train --add OLD MANIFEST -o NEW``)."""
    from rgbd_rbf.errors import InputError, TooFewSamplesError
    from rgbd_rbf.models.training import train

    try:
        model = train(args.manifest, **_train_options(args))
    except TooFewSamplesError as err:  # the library's advice names API parameters
        raise InputError(_too_few_samples(args, err)) from err
    model.save(args.output)
    _print_trained(args, model)
    return 0


def _too_few_samples(args: argparse.Namespace, err: Any) -> str:
    """Answer a class with too few samples in the command line's terms: what to add, or run."""
    more = f"add views of {err.label!r} to the manifest"
    if err.need == "width":
        return (
            f"{args.manifest}: class {err.label!r} has one distinct signature in split "
            f"{args.split!r} and no class trained with it has two, so its RBF width (eq. 5) "
            f"cannot be set: {more}, or rows of a class with two views or more"
        )
    had = f"class {err.label!r} has {err.count} sample{'s' * (err.count != 1)}"
    where = f"{args.manifest}: {had} in split {args.split!r}"
    if args.add is not None:
        return (
            f"{where}; the model of --add calibrates its coverage on held-out views and needs "
            f"at least 2 of each class: {more}, or train them all anew with --preset paper"
        )
    fix = "leave out --coverage" if args.preset == "paper" else "train with --preset paper"
    return (
        f"{where}; coverage calibration holds views out and needs at least 2 of each class: "
        f"{more}, or {fix} (uncalibrated sets)"
    )


def _train_options(args: argparse.Namespace) -> dict[str, Any]:
    """Return the keyword arguments of `rgbd_rbf.train` given on the command line."""
    return {
        "split": args.split, "preset": args.preset, "add": args.add, "coverage": args.coverage,
        "sigma_coef": args.sigma_coef, "settings": c.paper_settings(args),
        "n_jobs": args.workers, "client": args.dask, **c.feature_options(args),
    }  # fmt: skip


def _print_trained(args: argparse.Namespace, model: Any) -> None:
    """Print the skipped rows (stderr), then what was trained (one line)."""
    c.report_skipped(model.run.problems, args.manifest)
    print(f"{args.output}: {model.run.summary()}; classes {', '.join(map(str, model.classes_))}")


def cmd_evaluate(args: argparse.Namespace) -> int:
    """``evaluate MODEL MANIFEST [--split test] [--json] [--fuse-views K]``."""
    from rgbd_rbf.evaluation.model_evaluation import evaluate

    result = evaluate(
        args.model, args.manifest, split=args.split, fuse_views=args.fuse_views,
        rule=args.fusion_rule, fallback=args.fallback, settings=c.paper_settings(args),
        **c.feature_options(args),
    )  # fmt: skip
    c.report_skipped(result.problems, args.manifest)
    print(result.to_json() if args.json else result.to_text())
    return 0
