"""Region overlays: each segmented region tinted, with its label set written on it (Pillow)."""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

from rgbd_rbf.errors import InputError

__all__ = ["BACKGROUND_GREY", "overlay_regions", "region_colours"]

BACKGROUND_GREY = (96, 96, 96)
"""Tint of the regions that are no object (not classified) in an overlay."""


def region_colours(n_regions: int) -> np.ndarray:
    """Return ``(n_regions + 1, 3) uint8`` distinct colours; row 0 (no region) is black.

    Examples
    --------
    >>> region_colours(2)[0].tolist()
    [0, 0, 0]
    """
    # golden-ratio hue steps keep neighbouring labels apart, the same on every run
    hue = (np.arange(n_regions) * 0.618034) % 1.0
    k = (np.array([5.0, 3.0, 1.0])[None, :] + hue[:, None] * 6.0) % 6.0
    rgb = 1.0 - 0.75 * np.clip(np.minimum(k, 4.0 - k), 0.0, 1.0)
    return np.vstack([np.zeros((1, 3)), 255 * rgb]).astype(np.uint8)


def overlay_regions(
    color: np.ndarray | None,
    labels: np.ndarray,
    texts: Mapping[int, str] | None = None,
    *,
    alpha: float = 0.5,
    planes: Sequence[np.ndarray] | None = None,
    background: Collection[int] = (),
) -> np.ndarray:
    """Tint each region of ``labels`` over the colour image and write a text at its centre.

    Parameters
    ----------
    color : (H, W, 3) uint8 or None
        The frame's colour image; None draws on grey.
    labels : (H, W) int
        Region labels, 0 = no region.
    texts : mapping of int to str, optional
        Text per region label (e.g. ``"3: {cup, bowl}"``).
    alpha : float in [0, 1]
        Opacity of the tint.
    planes : sequence of (H, W) bool, optional
        Removed support planes, drawn as dark diagonal stripes and named ``P1``, ``P2`` … at
        their centre (the dominant plane first).
    background : collection of int, optional
        Regions that are no object (not classified): tinted in one grey, never named.

    Returns
    -------
    (H, W, 3) uint8

    Raises
    ------
    InputError
        If ``color``, ``labels`` and ``planes`` disagree in shape.

    Examples
    --------
    >>> img = overlay_regions(np.zeros((4, 4, 3), np.uint8), np.eye(4, dtype=int), {1: "a"})
    >>> img.dtype, img.shape
    (dtype('uint8'), (4, 4, 3))
    >>> grey = overlay_regions(None, np.ones((2, 2), int), {1: "a"}, alpha=1.0, background={1})
    >>> grey[0, 0].tolist()
    [96, 96, 96]
    """
    lab = np.asarray(labels)
    base = np.full((*lab.shape, 3), 128, np.uint8) if color is None else np.asarray(color)
    if lab.ndim != 2 or base.shape != (*lab.shape, 3):
        raise InputError(
            f"overlay needs labels (H, W) and colour (H, W, 3) of the same H, W; got "
            f"{lab.shape} and {base.shape}"
        )
    n = int(lab.max(initial=0))
    colours = region_colours(n)
    muted = np.array(sorted(r for r in background if 0 < r <= n), dtype=np.int64)
    colours[muted] = BACKGROUND_GREY
    tint = colours[np.clip(lab, 0, n)]
    inside = (lab > 0)[..., None]
    out = np.where(inside, (1 - alpha) * base + alpha * tint, base).astype(np.uint8)
    if planes:
        out = _draw_planes(out, lab.shape, planes)
    named = {r: t for r, t in (texts or {}).items() if r not in set(muted.tolist())}
    return _draw_texts(out, lab, named)


def _draw_planes(image: np.ndarray, shape: tuple[int, ...], planes: Sequence[Any]) -> np.ndarray:
    """Stripe each removed plane's pixels and write ``P<k>`` at its median pixel."""
    rows, cols = np.indices(shape)
    stripes = ((rows + cols) // 4) % 2 == 0
    out = image.copy()
    for mask in planes:
        m = np.asarray(mask, dtype=bool)
        if m.shape != shape:
            raise InputError(f"plane masks must have the labels' shape {shape}; got {m.shape}")
        out[m & stripes] = (0.35 * out[m & stripes]).astype(np.uint8)
    pil = Image.fromarray(out)
    draw = ImageDraw.Draw(pil)
    for k, mask in enumerate(planes, start=1):
        r, c = np.nonzero(np.asarray(mask, dtype=bool))
        if r.size:
            xy = (float(np.median(c)), float(np.median(r)))
            draw.text(xy, f"P{k}", fill=(255, 255, 0), anchor="mm", stroke_width=2,
                      stroke_fill=(0, 0, 0))  # fmt: skip
    return np.asarray(pil)


def _draw_texts(image: np.ndarray, labels: np.ndarray, texts: Mapping[int, str]) -> np.ndarray:
    pil = Image.fromarray(image)
    draw = ImageDraw.Draw(pil)
    for region, text in texts.items():
        rows, cols = np.nonzero(labels == region)
        if rows.size:
            xy = (float(np.median(cols)), float(np.median(rows)))
            draw.text(
                xy, text, fill=(255, 255, 255), anchor="mm", stroke_width=2, stroke_fill=(0, 0, 0)
            )
    return np.asarray(pil)
