"""The project's exception types.

Every error a user can cause is one of these, so that the CLI can print one clear line and
exit with code 2, and library users can catch them by kind. They subclass the built-in types
(``ValueError``, ``OSError``) that callers already expect.
"""

from __future__ import annotations

from os import PathLike

__all__ = [
    "BuildError",
    "FileFormatError",
    "InputError",
    "MissingExtraError",
    "ModelFileError",
    "NoPlaneFoundError",
    "RGBDRBFError",
    "TooFewSamplesError",
]


class RGBDRBFError(Exception):
    """Base class of every error raised on purpose by rgbd-rbf.

    Examples
    --------
    >>> issubclass(InputError, RGBDRBFError) and issubclass(FileFormatError, RGBDRBFError)
    True
    """


class InputError(RGBDRBFError, ValueError):
    """An argument has the wrong shape, type, range or content (arrays, labels, parameters).

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.segmentation import segment_points
    >>> try:
    ...     segment_points(np.zeros((4, 3)), max_gap=0.01)
    ... except ValueError as err:  # InputError is a ValueError
    ...     print(type(err).__name__, str(err).split(";")[0])
    InputError xyz must be an organized (H, W, 3) cloud of metres
    """


class FileFormatError(RGBDRBFError, OSError):
    """A file cannot be read as what it claims to be.

    Parameters
    ----------
    path : str or path-like
        The file in question; it starts the message.
    problem : str
        What is wrong, and where possible what would fix it.

    Examples
    --------
    >>> err = FileFormatError("scene.pcd", "truncated: header says 307200 points, data holds 12")
    >>> str(err)
    'scene.pcd: truncated: header says 307200 points, data holds 12'
    """

    def __init__(self, path: str | PathLike[str], problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")

    def __str__(self) -> str:
        return f"{self.path}: {self.problem}"

    # keep the two-argument constructor through copy/pickle
    def __reduce__(self) -> tuple[type, tuple[object, str]]:
        return (type(self), (self.path, self.problem))


class ModelFileError(FileFormatError):
    """A saved model is truncated, tampered with, of a newer format, or not a model at all.

    Examples
    --------
    >>> err = ModelFileError("model.npz", "not a zip archive")
    >>> isinstance(err, OSError), str(err)
    (True, 'model.npz: not a zip archive')
    """


class MissingExtraError(RGBDRBFError, ImportError):
    """An optional dependency is not installed; the message names the extra that brings it.

    Parameters
    ----------
    what : str
        What needs it ("reading a binary_compressed PCD").
    extra : str
        The extra of ``pip install 'rgbd-rbf[extra]'``.
    install : str, optional
        What to run instead of that ``pip install``, when pip alone does not bring it.

    Examples
    --------
    >>> str(MissingExtraError("reading ROS bags", "bags"))
    "reading ROS bags needs the optional extra 'bags': pip install 'rgbd-rbf[bags]'"
    >>> str(MissingExtraError("the node", "ros", install="run `make ros`"))
    "the node needs the optional extra 'ros': run `make ros`"
    """

    def __init__(self, what: str, extra: str, *, install: str | None = None) -> None:
        self.extra = extra
        install = install or f"pip install 'rgbd-rbf[{extra}]'"
        super().__init__(f"{what} needs the optional extra {extra!r}: {install}")


class BuildError(RGBDRBFError, RuntimeError):
    """A build rgbd-rbf runs failed on this machine (no C compiler, a failed link).

    A runtime failure of the environment, not bad input: the CLI exits with code 1.

    Examples
    --------
    >>> isinstance(BuildError("no C compiler"), RuntimeError)
    True
    """


class NoPlaneFoundError(InputError):
    """No dominant support plane was found in a scene where one was asked for.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.segmentation import fit_plane_ransac
    >>> try:
    ...     fit_plane_ransac(np.random.default_rng(0).normal(size=(500, 3)))
    ... except NoPlaneFoundError as err:
    ...     print(str(err).split(":")[0])
    no dominant plane
    """


class TooFewSamplesError(InputError):
    """A class has too few samples for what its training needs.

    Parameters
    ----------
    message : str
        The whole message (what was needed, for which class, and what to pass instead).
    label : str
        The class.
    count : int
        Its samples (or, for ``need="width"``, its distinct points).
    need : {"calibration", "width"}
        What they were too few for: the held-out folds of a calibrated coverage (two samples
        of each class), or the width of its RBFs (eq. 5: two distinct points of the class, or
        of some class, in every feature group).

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf import RBFSetClassifier
    >>> X, y = np.random.default_rng(0).normal(size=(5, 12)), ["a"] * 4 + ["b"]
    >>> try:
    ...     RBFSetClassifier(coverage=0.9).fit(X, y)
    ... except TooFewSamplesError as err:
    ...     print(err.label, err.count, err.need)
    b 1 calibration
    """

    def __init__(self, message: str, *, label: str, count: int, need: str) -> None:
        super().__init__(message)
        self.label, self.count, self.need = label, count, need

    def renamed(self, message: str) -> TooFewSamplesError:
        """Return the same error with another message (a prefix naming the file, ...).

        Examples
        --------
        >>> err = TooFewSamplesError("class 'b' has 1", label="b", count=1, need="calibration")
        >>> moved = err.renamed(f"few.csv: {err}")
        >>> str(moved), moved.label
        ("few.csv: class 'b' has 1", 'b')
        """
        return TooFewSamplesError(message, label=self.label, count=self.count, need=self.need)

    # keep the keyword-only constructor through copy/pickle (joblib workers)
    def __reduce__(self) -> tuple[object, ...]:
        return (_too_few, (str(self), self.label, self.count, self.need))


def _too_few(message: str, label: str, count: int, need: str) -> TooFewSamplesError:
    return TooFewSamplesError(message, label=label, count=count, need=need)
