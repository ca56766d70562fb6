"""What the subcommands share: one-line errors, progress, feature options, frames, outputs.

Every file the CLI writes goes through a temporary file and a rename, so an interrupted run
never leaves a half-written output behind.
"""

from __future__ import annotations

import argparse
import functools
import io
import json
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

if TYPE_CHECKING:  # numpy is imported where used: `rgbd-rbf --help` and argparse errors stay fast
    import numpy as np

PROG = "rgbd-rbf"


#: the exit status of every subcommand, as argparse and PCL's tools use them (README, --help)
EXIT_USAGE = 2
EXIT_FAILURE = 1
EXIT_CODES = """exit status:
  0    success
  1    runtime failure: the system refused a read or a write (permission denied, disk
       full, I/O error), an optional extra is missing, out of memory, the C compiler
       failed (compile), the kernels are not compiled (compile --check)
  2    usage error or bad input: a wrong option or value (as argparse), a missing,
       damaged or wrong-kind file
  130  interrupted (Ctrl-C)"""


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block), exit code 2, the exit codes in --help."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("epilog", EXIT_CODES)
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{PROG}: error: {printable(message)} (see '{self.prog} --help')\n")


# ---------------------------------------------------------------------------------------------
# options


def bounded(kind: str, convert: Callable[[str], Any] = float) -> Callable[[str], Any]:
    """Return an argparse ``type``: a number within `rgbd_rbf._runtime.limits.RANGES`[kind].

    A value out of range is an argparse error naming the option (exit code 2), before the
    subcommand runs.

    Examples
    --------
    >>> bounded("max_gap")("0.02")
    0.02
    """

    def parse(text: str) -> Any:
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected {'an integer' if convert is int else 'a number'}; got {text!r}"
            ) from None
        from rgbd_rbf._runtime.limits import check_range
        from rgbd_rbf.errors import InputError

        try:
            check_range(kind, value)
        except InputError as err:
            raise argparse.ArgumentTypeError(str(err)) from None
        return value

    parse.__name__ = kind
    return parse


def add_common(p: argparse.ArgumentParser) -> None:
    """``-q/--quiet`` on every subcommand."""
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def add_feature_options(p: argparse.ArgumentParser) -> None:
    """Signature settings, cache and strictness of manifest-reading subcommands."""
    p.add_argument(
        "--paper-features",
        action="store_true",
        help="the paper's signature: no cleaning, millimetres, hue in degrees",
    )
    p.add_argument("--no-cache", action="store_true", help="do not read/write the signature cache")
    p.add_argument("--strict", action="store_true", help="stop at the first bad manifest row")


def add_frame_options(p: argparse.ArgumentParser) -> None:
    """How to read depth+colour frames and segment them."""
    p.add_argument("--color", help="colour image of a depth frame")
    p.add_argument("--intrinsics", help="preset (kinect_v1, uw) or a JSON file; default kinect_v1")
    p.add_argument("--depth-encoding", default="mm", help="depth PNG encoding (default mm)")
    add_region_options(p)


def add_region_options(p: argparse.ArgumentParser) -> None:
    """``--max-gap``, ``--min-size``, ``--keep-plane`` and ``--mode`` of the segmentation."""
    p.add_argument("--max-gap", type=bounded("max_gap"), help="largest gap inside a region, metres")
    p.add_argument("--min-size", type=bounded("min_size", int), help="smallest region kept, pixels")
    p.add_argument("--keep-plane", action="store_true", help="do not remove the support plane")
    add_mode_option(p)


def add_mode_option(p: argparse.ArgumentParser) -> None:
    """``--mode convexity|depth-gap``: the segmentation (``segment_options`` passes it on)."""
    p.add_argument(
        "--mode",
        choices=("convexity", "depth-gap"),
        default="convexity",
        help="convexity (default: every support out, touching objects parted at concave "
        "creases) or depth-gap (the paper's, PCL-identical)",
    )


def add_background_option(p: argparse.ArgumentParser) -> None:
    """``--background mark|drop|keep``: regions that are no object, before the classifier."""
    p.add_argument(
        "--background",
        choices=("mark", "drop", "keep"),
        help="regions that are no object (in the convexity mode by the background score the "
        "package ships, learned from their geometry and signature; otherwise by hand-set "
        "tests: too far, too large, flat on the support, floating above it, too small, cut by "
        "the frame's border, thin, attached to other regions without a depth gap): mark = "
        "listed, not classified (the default); drop = left out; keep = classified like any "
        "region (the depth-gap mode's default)",
    )
    p.add_argument(
        "--background-rule",
        metavar="score|hand|FILE",
        help="the background test: score = the score the package ships (the convexity "
        "mode's default), hand = the hand-set tests (the depth-gap mode's default), or a "
        "background score file (.npz) written by rgbd_rbf.features.BackgroundScore.save",
    )


def progress(args: argparse.Namespace) -> bool:
    """Show a progress bar: not with ``--quiet``, and only on a terminal."""
    return not getattr(args, "quiet", False) and sys.stderr.isatty()


def paper_settings(args: argparse.Namespace) -> Any:
    """``--paper-features``: `PAPER_SETTINGS`, else None (a model's own settings apply)."""
    if not getattr(args, "paper_features", False):
        return None
    from rgbd_rbf.datasets.table import PAPER_SETTINGS

    return PAPER_SETTINGS


def feature_settings(args: argparse.Namespace) -> Any:
    """Return the signature of a command without a model: ``--paper-features`` or the default."""
    from rgbd_rbf.datasets.table import DEFAULT_SETTINGS

    return paper_settings(args) or DEFAULT_SETTINGS


def feature_options(args: argparse.Namespace) -> dict[str, Any]:
    """``cache``, ``progress`` and ``strict`` of `compute_features` from the command line."""
    cache = not args.no_cache and usable_cache()
    return {"cache": cache, "progress": progress(args), "strict": args.strict}


def trained_model(args: argparse.Namespace, path: str) -> Any:
    """`TrainedModel.load` of ``path`` (a `SetPredictor` inside for ``predict_only`` parsers).

    A subcommand that only predicts sets ``predict_only`` in its parser's defaults: its model
    is then read without importing scikit-learn (seconds less start-up). ``--paper-features``
    is checked against the model's own signature.
    """
    from rgbd_rbf.models.trained import TrainedModel

    predict_only = getattr(args, "predict_only", False)
    return TrainedModel.load(path, predict_only=predict_only, settings=paper_settings(args))


def segment_options(args: argparse.Namespace) -> dict[str, Any]:
    """Segmentation options given on the command line (the library defaults otherwise)."""
    opts: dict[str, Any] = {"remove_plane": not args.keep_plane}
    if getattr(args, "mode", "convexity") != "convexity":
        opts["mode"] = args.mode
    if args.max_gap is not None:
        opts["max_gap"] = args.max_gap
    if args.min_size is not None:
        opts["min_size"] = args.min_size
    if getattr(args, "background", None) is not None:  # classifying commands only
        opts["background"] = args.background
    if getattr(args, "background_rule", None) is not None:
        opts["background_rule"] = background_rule(args.background_rule)
    return opts


@functools.cache
def background_rule(name: str) -> Any:
    """``--background-rule``: the shipped score, the hand-set tests or a score file (read once).

    Examples
    --------
    >>> type(background_rule("hand")).__name__
    'BackgroundRule'
    """
    from rgbd_rbf.errors import InputError
    from rgbd_rbf.features import (
        DEFAULT_BACKGROUND_RULE,
        BackgroundScore,
        default_background_score,
    )

    if name == "hand":
        return DEFAULT_BACKGROUND_RULE
    if name == "score":
        score = default_background_score()
        if score is None:
            raise InputError("--background-rule score: this installation ships no background score")
        return score
    return BackgroundScore.load(name)  # a missing or damaged file: one ModelFileError line


# ---------------------------------------------------------------------------------------------
# manifests and feature tables


def features(
    args: argparse.Namespace, manifest: str, *, n_jobs: int | None = None, client: Any = None
) -> Any:
    """Feature table of ``manifest`` with the command line's settings; skipped rows reported.

    ``n_jobs`` / ``client``: where the rows are computed (`compute_features`; ``--workers`` /
    ``--dask`` of `scale`).
    """
    from rgbd_rbf.datasets.cache import compute_features

    table = compute_features(
        manifest, settings=feature_settings(args), n_jobs=n_jobs, client=client,
        **feature_options(args),
    )  # fmt: skip
    report_skipped(table.report.problems, manifest)
    return table


def usable_cache() -> bool:
    """Whether the signature cache can be written; if not, say so once and go without it."""
    from rgbd_rbf.datasets.cache import FeatureCache

    problem = FeatureCache().problem()
    if problem is not None:
        print(
            f"{PROG}: note: signature cache not usable ({problem}): computing without it",
            file=sys.stderr,
        )
    return problem is None


def report_skipped(problems: Sequence[Any], manifest: str) -> None:
    """Say on stderr how many manifest rows were skipped (bad rows)."""
    if problems:
        print(
            f"{PROG}: note: {manifest}: {len(problems)} row(s) skipped "
            f"(use --strict to stop at the first)",
            file=sys.stderr,
        )


def select(table: Any, split: str | None, manifest: str) -> Any:
    """Rows of ``split``; an empty selection is a user error naming the manifest."""
    from rgbd_rbf.errors import InputError

    chosen = table.select(split)
    if len(chosen) == 0:
        raise InputError(f"{manifest}: no object in split {split!r}")
    return chosen


# ---------------------------------------------------------------------------------------------
# outputs (atomic)


def write_bytes(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file, then rename)."""
    from rgbd_rbf.io import atomic_write

    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write(path, lambda handle: handle.write(data))


def write_text(path: Path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return write_bytes(path, text.encode("utf-8"))


def write_png(path: Path, image: np.ndarray) -> Path:
    """Write an image array (uint8 RGB or uint16 labels) as PNG, atomically."""
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(image).save(buffer, format="PNG")
    return write_bytes(path, buffer.getvalue())


def save_figure(fig: Any, path: Path) -> Path:
    """Save a matplotlib figure as PNG atomically and close it."""
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=120)
    plt.close(fig)
    return write_bytes(path, buffer.getvalue())


@contextmanager
def about(path: Path) -> Iterator[None]:
    """Prefix an input error with the file it is about (``<file>: <problem>``)."""
    from rgbd_rbf.errors import InputError

    try:
        yield
    except InputError as err:
        if str(err).startswith(str(path)):
            raise
        raise InputError(f"{path}: {err}") from err


def sets_text(labels: Sequence[str]) -> str:
    """Write a label set as people do: ``{a, b}`` (control characters escaped, `printable`)."""
    return "{" + ", ".join(printable(str(label)) for label in labels) + "}"


def printable(text: str) -> str:
    r"""Return ``text`` on one line, its control and direction characters escaped.

    A file name or a label may hold a newline (one message would take two lines) or U+202E,
    which turns what follows around on a terminal; both are shown as escapes.

    Examples
    --------
    >>> printable("a\nb.pcd: bad"), printable("cup\u202eevil")
    ('a\\nb.pcd: bad', 'cup\\u202eevil')
    """
    return "".join(_escaped(ch) for ch in text)


def _escaped(ch: str) -> str:
    import unicodedata

    if unicodedata.category(ch) not in ("Cc", "Cf", "Zl", "Zp"):
        return ch
    if ch in "\n\r\t":
        return repr(ch)[1:-1]
    code = ord(ch)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def region_text(obj: dict[str, Any]) -> str:
    """One line of a region (``DetectedObject.to_dict()``): its set, or why it is background."""
    what = (
        f"background ({obj['background']})" if obj.get("background") else sets_text(obj["labels"])
    )
    return f"region {obj['region']} ({obj['n_points']} px): {what}"


# ---------------------------------------------------------------------------------------------
# frames and objects


def scene_stem(frame: Path, folder: Path) -> Path:
    """Return the stem of ``frame``'s outputs in ``folder``: its name up to the first dot."""
    return folder / frame.name.split(".")[0]


def scene_files(stem: Path) -> list[Path]:
    """Return the files `write_scene` writes for ``stem``, in its order."""
    return [stem.with_name(stem.name + suffix) for suffix in SCENE_SUFFIXES]


#: the files of one segmented frame: label image (uint16 PNG), regions (JSON), overlay (PNG)
SCENE_SUFFIXES = (".labels.png", ".regions.json", ".overlay.png")


def write_scene(
    scene: Any,
    stem: Path,
    texts: dict[int, str] | None = None,
    background: dict[int, str] | None = None,
) -> list[Path]:
    """Write ``<stem>.labels.png`` (uint16), ``<stem>.regions.json``, ``<stem>.overlay.png``.

    ``background``: region → why it is no object; listed in the JSON, grey and unnamed in
    the overlay.
    """
    import numpy as np

    from rgbd_rbf.features import oriented_box
    from rgbd_rbf.plots import overlay_regions
    from rgbd_rbf.segmentation import region_indices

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
                "box_m": oriented_box(pts).to_dict(),
                **({"labels_text": texts[k]} if texts and k in texts else {}),
                **({"background": background[k]} if background and k in background else {}),
            }
        )
    meta: dict[str, Any] = {
        "n_regions": scene.n_regions,
        "plane_removed": scene.plane_inliers is not None,
    }
    planes = getattr(scene, "planes", None)
    if planes is not None:  # the convexity mode: every support surface removed
        meta["support_planes"] = [p.to_dict() for p in planes]
    labels_png, regions_json, overlay_png = scene_files(stem)
    return [
        write_png(labels_png, scene.labels.astype(np.uint16)),
        write_text(regions_json, json.dumps({**meta, "regions": regions}, indent=2) + "\n"),
        write_png(
            overlay_png,
            overlay_regions(
                scene.rgb,
                scene.labels,
                texts,
                planes=[p.mask for p in planes or ()] or None,
                background=set(background or ()),
            ),
        ),
    ]


def object_points(path: Path, *, clean: bool = True) -> tuple[np.ndarray, np.ndarray] | None:
    """Points and colours when ``path`` holds one object (cloud or UW crop), else None.

    ``clean``: drop flying pixels and background from a UW crop, as the model's recorded
    signature settings say (``FeatureSettings.clean``).
    """
    from rgbd_rbf.datasets.manifest import ManifestRow
    from rgbd_rbf.datasets.samples import load_object

    if path.name.endswith("_crop.png"):
        return load_object(ManifestRow(path, ""), clean=clean)
    if path.suffix.lower() in (".pcd", ".ply"):
        from rgbd_rbf.io import read_pcd, read_ply

        cloud = (read_pcd if path.suffix.lower() == ".pcd" else read_ply)(path)
        if not cloud.is_organized:
            return load_object(ManifestRow(path, ""))
    return None
