"""``train`` and ``evaluate``: fit and save a model, measure its label sets."""

from __future__ import annotations

import argparse
import json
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
        default="robust",
        choices=("robust", "paper"),
        help="robust: calibrated sets that hold on new viewpoints (default); "
        "paper: the paper's classifier, Table III's 2nd configuration",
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


class _PresetHelp(argparse.HelpFormatter):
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


def _classifier_params(args: argparse.Namespace) -> dict[str, Any]:
    """Return the overrides of the preset given on the command line."""
    params: dict[str, Any] = {}
    if args.sigma_coef is not None:
        params["sigma_coef"] = args.sigma_coef
    if args.coverage == "none" and args.preset != "paper":
        from rgbd_rbf.errors import InputError

        raise InputError(
            f"--coverage none needs --preset paper: the {args.preset} preset's one distance "
            "threshold (its rejection of unknown objects) is calibrated on held-out groups"
        )
    if args.coverage is not None:
        params["coverage"] = None if args.coverage == "none" else args.coverage
    return params


def cmd_train(args: argparse.Namespace) -> int:
    """``train MANIFEST -o MODEL`` (or ``train --add OLD MANIFEST -o NEW``)."""
    from rgbd_rbf.models.persistence import save_model

    # a model grows with the signature it was trained on
    base, metadata, _ = c.model_and_settings(args, args.add) if args.add else (None, {}, None)
    with scale.client(args) as dask:
        # in this process unless --workers/--dask say otherwise (--workers 1 is serial)
        table = scale.features(args, args.manifest, dask, metadata)
        table = c.select(table, args.split, args.manifest)
        if args.add:
            model, note = _add_classes(base, table)
        else:
            model = _fit(args, table, dask)
            note = f"{len(table)} objects, preset {args.preset}"
            metadata = {"features": vars(c.settings(args)), "preset": args.preset}
    save_model(model, args.output, metadata={**metadata, "manifest": str(args.manifest)})
    print(f"{args.output}: {note}; classes {', '.join(map(str, model.classes_))}")
    return 0


def _fit(args: argparse.Namespace, table: Any, dask: Any) -> Any:
    """Fit the preset on ``table``.

    Classes train in parallel when asked and when they are independent (uncalibrated,
    unscaled); otherwise serially, with the calibration groups of the table's views.
    """
    from rgbd_rbf.classify import PRESETS, RBFSetClassifier
    from rgbd_rbf.datasets import calibration_groups
    from rgbd_rbf.models.parallel import coupled_options, fit_parallel

    params = {**PRESETS[args.preset], **_classifier_params(args)}
    if scale.parallel(args) and not coupled_options(params):
        return fit_parallel(table.X, table.y, args.workers, client=dask, **params)
    groups = calibration_groups(table.objects, table.views)
    return RBFSetClassifier(**params).fit(table.X, table.y, groups=groups)


def _add_classes(model: Any, table: Any) -> tuple[Any, str]:
    """``--add``: train the manifest's classes into a loaded model, the others untouched."""
    from rgbd_rbf.datasets import calibration_groups

    before = [str(k) for k in model.classes_]
    model.partial_fit(table.X, table.y, groups=calibration_groups(table.objects, table.views))
    return model, f"classes {', '.join(before)} kept unchanged"


def cmd_evaluate(args: argparse.Namespace) -> int:
    """``evaluate MODEL MANIFEST [--split test] [--json] [--fuse-views K]``."""
    from rgbd_rbf.errors import InputError
    from rgbd_rbf.evaluation import evaluate_fused, set_metrics

    if args.fuse_views < 1:
        raise InputError(f"--fuse-views must be >= 1; got {args.fuse_views}")
    model, metadata, _ = c.model_and_settings(args, args.model)
    table = c.select(c.features(args, args.manifest, metadata), args.split, args.manifest)
    params = {
        "model": str(args.model),
        "manifest": str(args.manifest),
        "split": args.split,
        "features": vars(c.settings(args, metadata)),
        **c.model_parameters(model),
    }
    if args.fuse_views > 1:
        fused = evaluate_fused(
            model,
            table.X,
            table.y,
            table.objects,
            args.fuse_views,
            rule=args.fusion_rule,
            fallback=args.fallback,
        )
        fused["parameters"] = {**params, **fused["parameters"]}
        print(json.dumps(fused) if args.json else _fused_text(fused))
        return 0
    report = set_metrics(model.predict_set(table.X), table.y, model.classes_)
    if args.json:
        print(json.dumps({**report.to_dict(), "parameters": params}))
    else:
        print(c.report_text(report))
    return 0


def _fused_text(fused: dict[str, Any]) -> str:
    """Short human-readable summary of a fused evaluation."""
    o, p = fused["overall"], fused["parameters"]
    lines = [
        f"{p['n_groups']} groups of {p['fuse_views']} views ({p['rule']}): coverage "
        f"{100 * (o['coverage'] or 0):.1f} %, {o['mean_labels'] or 0:.2f} labels, "
        f"{o['singleton_correct']} singleton-correct of {o['n']}"
    ]
    for name, m in fused["per_class"].items():
        lines.append(f"  {name:<14} n={m['n']:<4} coverage {100 * (m['coverage'] or 0):5.1f} %")
    return "\n".join(lines)
