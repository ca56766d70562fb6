"""``train`` and ``evaluate``: fit and save a model, measure its label sets."""

from __future__ import annotations

import argparse
import json
from typing import Any

from . import _common as c
from . import scale


def register(sub: Any) -> None:
    """Add the ``train`` and ``evaluate`` subcommands."""
    p = sub.add_parser("train", help="train the RBF networks on a manifest split")
    p.add_argument("manifest", metavar="MANIFEST")
    p.add_argument("-o", "--output", required=True, metavar="MODEL")
    p.add_argument("--split", default="train")
    p.add_argument("--sigma-coef", type=float, default=2.1)
    p.add_argument(
        "--add",
        metavar="MODEL",
        help="add the manifest's classes to this saved model; its other classes stay unchanged",
    )
    c.add_feature_options(p)
    scale.add_scale_options(p)
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("evaluate", help="set metrics of a model on a manifest split")
    p.add_argument("model", metavar="MODEL")
    p.add_argument("manifest", metavar="MANIFEST")
    p.add_argument("--split", default="test")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument(
        "--fuse-views",
        type=int,
        default=1,
        metavar="K",
        help="fuse the label sets of K views of the same object (default 1: no fusion)",
    )
    p.add_argument(
        "--fusion-rule",
        default="intersection",
        choices=("intersection", "product", "mean", "min", "geometric"),
        help="how K views are fused (default intersection, union when it empties)",
    )
    c.add_feature_options(p)
    p.set_defaults(func=cmd_evaluate)


def cmd_train(args: argparse.Namespace) -> int:
    """``train MANIFEST -o MODEL`` (or ``train --add OLD MANIFEST -o NEW``)."""
    from rgbd_rbf.classify import RBFSetClassifier
    from rgbd_rbf.persistence import load_model, save_model

    if scale.parallel(args):
        return scale.train(args)
    table = c.select(c.features(args, args.manifest), args.split, args.manifest)
    if args.add:
        model = load_model(args.add)
        before = [str(k) for k in model.classes_]
        model.partial_fit(table.X, table.y)
        note = f"classes {', '.join(before)} kept unchanged"
    else:
        model = RBFSetClassifier(sigma_coef=args.sigma_coef).fit(table.X, table.y)
        note = f"{len(table)} objects"
    save_model(model, args.output)
    print(f"{args.output}: {note}; classes {', '.join(map(str, model.classes_))}")
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    """``evaluate MODEL MANIFEST [--split test] [--json] [--fuse-views K]``."""
    from rgbd_rbf.errors import InputError
    from rgbd_rbf.evaluation import evaluate_fused, set_metrics
    from rgbd_rbf.persistence import load_model

    if args.fuse_views < 1:
        raise InputError(f"--fuse-views must be >= 1; got {args.fuse_views}")
    model = load_model(args.model)
    table = c.select(c.features(args, args.manifest), args.split, args.manifest)
    params = {
        "model": str(args.model),
        "manifest": str(args.manifest),
        "split": args.split,
        "features": vars(c.settings(args)),
        **c.model_parameters(model),
    }
    if args.fuse_views > 1:
        fused = evaluate_fused(
            model, table.X, table.y, table.objects, args.fuse_views, rule=args.fusion_rule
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
