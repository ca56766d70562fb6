"""``manifest`` and ``features``: describe data, compute its signatures."""

from __future__ import annotations

import argparse
import io
from pathlib import Path
from typing import Any

from . import _common as c
from . import scale
from ._paths import Output, PathRoles, check_not_read

LAYOUT_CHOICES = ("mosd", "uw-objects", "uw-pcd", "uw-scenes-v1", "all")


def register(sub: Any) -> None:
    """Add the ``manifest`` and ``features`` subcommands."""
    p = sub.add_parser("manifest", help="write the manifest of a known data layout")
    p.add_argument("root", metavar="DIR")
    p.add_argument("--layout", required=True, choices=LAYOUT_CHOICES)
    p.add_argument(
        "-o", "--output", required=True, metavar="MANIFEST",
        help="manifest CSV to write (replaced when it exists; inside DIR too, but never "
        "onto a file the layout reads)",
    )  # fmt: skip
    p.add_argument("--split-rule", default="default", choices=("default", "extrapolate", "random"))
    p.add_argument("--seed", type=c.bounded("seed", int), default=0)
    p.add_argument(
        "--regions",
        default="ground-truth",
        choices=("ground-truth", "segmented"),
        help="mOSD objects from their ground-truth masks (default) or from the regions of each "
        "frame's default segmentation, matched to the ground truth at IoU >= 0.5 (unmatched "
        "regions: label 'background'; objects no region matches are left out and counted)",
    )
    p.set_defaults(func=cmd_manifest, paths=PathRoles(inputs=("root",), outputs=_output_file))

    p = sub.add_parser("features", help="signatures of a manifest (CSV or .npz)")
    p.add_argument("manifest", metavar="MANIFEST")
    p.add_argument(
        "-o", "--output", required=True, metavar="FILE",
        help="feature table, CSV or .npz (replaced when it exists)",
    )  # fmt: skip
    c.add_feature_options(p)
    scale.add_scale_options(p)
    p.set_defaults(func=cmd_features, paths=PathRoles(inputs=("manifest",), outputs=_output_file))


def _output_file(args: argparse.Namespace) -> list[Output]:
    return [Output(Path(args.output), "-o/--output")]


def cmd_manifest(args: argparse.Namespace) -> int:
    """``manifest DIR --layout … -o manifest.csv``."""
    from rgbd_rbf.datasets.layouts import layout_files, layout_rows
    from rgbd_rbf.datasets.manifest import write_manifest

    rows = layout_rows(
        args.root, args.layout, split_rule=args.split_rule, seed=args.seed, regions=args.regions
    )
    listed = layout_files(args.root, args.layout, rows)
    check_not_read(_output_file(args)[0], listed, f"the {args.layout} layout")
    write_manifest(rows, args.output)
    _print_manifest(args, rows)
    return 0


def _print_manifest(args: argparse.Namespace, rows: Any) -> None:
    """Print the objects per split (and, for segmented mOSD regions, the objects missed)."""
    from rgbd_rbf.datasets.layouts import format_split_counts, missed_objects

    print(f"{args.output}: {len(rows)} objects")
    print(format_split_counts(rows), end="")
    if args.regions == "segmented" and args.layout in ("mosd", "all"):
        missed = missed_objects(args.root)
        print(
            f"\nsegmented mOSD regions: {len(missed)} ground-truth objects matched by no region "
            "at IoU >= 0.5 (not in the manifest)"
        )


def cmd_features(args: argparse.Namespace) -> int:
    """``features MANIFEST -o FILE``: CSV, or ``.npz`` with X and the per-object columns."""
    with scale.client(args) as dask:
        table = scale.features(args, args.manifest, dask)
    out = Path(args.output)
    _write_table(table, out)
    print(f"{out}: {len(table)} signatures")
    return 0


def _write_table(table: Any, out: Path) -> None:
    """Write a feature table as CSV (`FeatureTable.save`) or, for ``.npz``, as arrays."""
    if out.suffix.lower() != ".npz":
        table.save(out)
        return
    import numpy as np

    buffer = io.BytesIO()
    columns = ("labels", "objects", "views", "splits", "paths")
    np.savez(buffer, X=table.X, **{name: getattr(table, name) for name in columns})
    c.write_bytes(out, buffer.getvalue())
