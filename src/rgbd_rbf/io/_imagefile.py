"""Decoding image files safely: known formats only, sizes checked before pixels are allocated.

Pillow decodes lazily: :func:`PIL.Image.open` reads only the header, :meth:`~PIL.Image.Image.load`
allocates ``width × height`` pixels and decodes. A damaged or hostile header can claim billions of
pixels in a few bytes, so the claimed size is checked against an absolute cap and against what
the file's bytes can expand to before ``load``. Pillow's own decompression-bomb check
(:data:`PIL.Image.MAX_IMAGE_PIXELS`) and its warnings about damaged files become
:class:`~rgbd_rbf.errors.FileFormatError` too.
"""

from __future__ import annotations

import warnings
from pathlib import Path

from PIL import Image, UnidentifiedImageError

from ..errors import FileFormatError

__all__ = ["DECODE_ERRORS", "IMAGE_FORMATS", "MAX_IMAGE_PIXELS", "open_image"]

#: the Pillow formats the readers accept (PGM/PPM are Pillow's "PPM"); the others (EPS would
#: start Ghostscript, for one) are refused without being tried
IMAGE_FORMATS = ("PNG", "TIFF", "PPM", "JPEG", "BMP")

#: 64 Mpixel: 8× the largest RGB-D colour frame in use (Azure Kinect 4096 × 3072 is 12.6 M)
MAX_IMAGE_PIXELS = 1 << 26

# deflate (PNG, TIFF) expands at most ~1032:1; JPEG less. 1100:1 of the file plus 16 MiB keeps
# every real image (an all-zero 640×480 depth PNG is ~700:1) and bounds what a lie can cost.
_MAX_EXPANSION = 1100
_SLACK_BYTES = 16 << 20

_BYTES_PER_PIXEL = {"1": 1, "L": 1, "P": 1, "I;16": 2, "I;16L": 2, "I;16B": 2, "I;16N": 2}

# What Pillow documents for a damaged file: Image.open raises UnidentifiedImageError (its
# plugins' SyntaxError / IndexError / TypeError / struct.error are turned into it) or
# ValueError, and DecompressionBombError past MAX_IMAGE_PIXELS; load() raises OSError
# ("image file is truncated", decoder errors), ValueError (a tile outside the image) or
# EOFError (a seek past the last frame); warnings are made errors above. Pillow's plugins
# signal a broken file with SyntaxError, which load() passes on from PNG chunks read after the
# pixels ("broken PNG file", found by the smoke fuzzer). Nothing broader, so that an
# IndexError or TypeError of our own reaches the fuzzer instead of "bad file". Shared with
# the bag readers' CompressedImage decoding (io._compressed): same decoder, same errors.
DECODE_ERRORS = (
    UnidentifiedImageError, OSError, ValueError, EOFError, SyntaxError,
    Image.DecompressionBombError, Warning,
)  # fmt: skip


def _check_size(path: Path, image: Image.Image, file_size: int) -> None:
    width, height = image.size
    pixels = width * height
    if width < 1 or height < 1 or pixels > MAX_IMAGE_PIXELS:
        raise FileFormatError(
            path,
            f"image header claims {width} × {height} pixels; expected 1 to {MAX_IMAGE_PIXELS} "
            "pixels (a damaged header or a decompression bomb)",
        )
    need = pixels * _BYTES_PER_PIXEL.get(image.mode, 4)
    if need > _MAX_EXPANSION * file_size + _SLACK_BYTES:
        raise FileFormatError(
            path,
            f"image header claims {width} × {height} pixels ({need} bytes) from a "
            f"{file_size}-byte file: more than the file can hold (damaged header?)",
        )


def open_image(path: Path, formats: tuple[str, ...] = IMAGE_FORMATS) -> Image.Image:
    """Open and decode an image fully (file closed), every failure as FileFormatError.

    Parameters
    ----------
    path : Path
        An existing image file.
    formats : tuple of str
        Pillow format names to try (default :data:`IMAGE_FORMATS`).

    Returns
    -------
    PIL.Image.Image
        Decoded and detached from the file; ``format`` kept (PGM byte order depends on it).

    Raises
    ------
    FileFormatError
        Not one of ``formats``, a header claiming more pixels than allowed or than the file
        can hold, a damaged or truncated file (Pillow's warnings included).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import numpy as np
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "d.png"
    >>> Image.fromarray(np.zeros((2, 3), dtype=np.uint8)).save(p)
    >>> open_image(p).size
    (3, 2)
    """
    try:
        with warnings.catch_warnings():
            # a damaged file often decodes "with a warning": refuse it instead
            warnings.simplefilter("error")
            with Image.open(path, formats=formats) as image:
                _check_size(path, image, path.stat().st_size)
                image.load()
                loaded: Image.Image = image.copy()
                loaded.format = image.format
    except FileFormatError:
        raise
    except DECODE_ERRORS as err:
        what = f"{type(err).__name__}: {err}"
        raise FileFormatError(path, f"cannot decode the image ({what[:300]})") from err
    return loaded
