"""A learned background score: a fixed feature transform and gradient-boosted trees, in numpy.

`BackgroundScore` marks a region as background when its probability of being background
(the regions' geometry, 12-number signature and pixel count, through a fixed transform, into
an ensemble of regression trees) is at least a threshold. Everything is plain numbers: the
transform's offsets, means and scales, each tree's node arrays (scikit-learn's documented
``tree_`` arrays), the initial log-odds and the learning rate. It is evaluated in numpy, depth
by depth over all regions and trees at once, and stored as an ``.npz`` file without pickle.

Examples
--------
>>> SCORE_FEATURES[:3]
('depth', 'extent', 'top')
"""

from __future__ import annotations

import functools
import json
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_rbf.errors import InputError, ModelFileError
from rgbd_rbf.features._logistic import expit
from rgbd_rbf.features.background import RegionGeometry
from rgbd_rbf.features.signature import SIGNATURE_NAMES

__all__ = [
    "DEFAULT_SCORE_FILE",
    "SCORE_FEATURES",
    "BackgroundScore",
    "ScoreTransform",
    "default_background_score",
    "score_features",
]

GEOMETRY_COLUMNS = ("depth", "extent", "top", "base", "border", "thickness", "attached")
SCORE_FEATURES = (*GEOMETRY_COLUMNS, *SIGNATURE_NAMES, "pixels")
"""The score's input columns, in order: `RegionGeometry`'s, the signature's, the pixel count."""
LOG_COLUMNS = (
    "depth", "extent", "thickness", "size_1", "size_2", "size_3", "mass_1", "mass_2", "mass_3",
    "colour_var_1", "colour_var_2", "colour_var_3", "pixels",
)  # fmt: skip
"""Columns taken on a log scale (positive scales)."""
FORMAT = "rgbd_rbf.background_score"
FORMAT_VERSION = 1
_TREE_ARRAYS = ("children_left", "children_right", "feature", "threshold", "value")
#: The shipped default score (``benchmarks/select_background.py`` writes it when its second
#: rule chooses the trees on both rotations); absent, the hand-set tests are the default.
DEFAULT_SCORE_FILE = Path(__file__).parent / "data" / "background_score.npz"


def score_features(
    geometry: RegionGeometry, signatures: np.ndarray, pixels: np.ndarray
) -> np.ndarray:
    """Return ``(R, F)`` float64: the regions' columns in the order of :data:`SCORE_FEATURES`.

    Parameters
    ----------
    geometry : RegionGeometry
        The regions' geometry (a missing ``border``, ``thickness`` or ``attached`` is NaN).
    signatures : (R, 12) array
        The regions' signatures, SI units and cartesian colour.
    pixels : (R,) array
        Each region's pixel count.

    Examples
    --------
    >>> g = RegionGeometry(np.array([1.0]), np.array([0.1]), np.array([0.1]), np.array([0.0]))
    >>> score_features(g, np.zeros((1, 12)), np.array([50])).shape
    (1, 20)
    """
    n = geometry.depth.shape[0]
    columns = []
    for name in GEOMETRY_COLUMNS:
        value = getattr(geometry, name)
        columns.append(np.full(n, np.nan) if value is None else np.asarray(value, np.float64))
    sig = np.asarray(signatures, dtype=np.float64).reshape(n, len(SIGNATURE_NAMES))
    return np.column_stack([*columns, sig, np.asarray(pixels, dtype=np.float64)])


@dataclass(frozen=True, eq=False)
class ScoreTransform:
    """The fixed transform: log of the positive scales, standardised, NaN → 0 plus indicators.

    ``log(x + c)`` for the :data:`LOG_COLUMNS` (``c`` = 1 % of the column's median over the
    fitted rows), every column standardised by its mean and standard deviation over the fitted
    rows (a constant column scaled by 1), NaN replaced by 0 after standardising, and one
    indicator column (1 = missing) for every column with a NaN among the fitted rows.

    Attributes
    ----------
    offset : (F,) float64
        Added before the log; NaN = the column is not logged.
    mean, scale : (F,) float64
    flagged : (K,) int
        Columns with a missing-value indicator, appended in this order.

    Examples
    --------
    >>> X = np.abs(np.random.default_rng(0).normal(size=(30, len(SCORE_FEATURES))))
    >>> ScoreTransform.fit(X)(X).shape
    (30, 20)
    """

    offset: np.ndarray
    mean: np.ndarray
    scale: np.ndarray
    flagged: np.ndarray

    @classmethod
    def fit(cls, X: np.ndarray) -> ScoreTransform:
        """Return the transform fitted on ``X (N, F)`` (columns of :data:`SCORE_FEATURES`).

        Examples
        --------
        >>> X = np.ones((4, len(SCORE_FEATURES))); X[0, 2] = np.nan  # one region, no support
        >>> [SCORE_FEATURES[j] for j in ScoreTransform.fit(X).flagged]
        ['top']
        """
        offset = np.full(X.shape[1], np.nan)
        for name in LOG_COLUMNS:
            j = SCORE_FEATURES.index(name)
            column = X[:, j][np.isfinite(X[:, j])]
            median = float(np.median(column)) if column.size else 1.0
            offset[j] = 0.01 * median if median > 0 else 1e-9
        L = _logged(X, offset)
        finite = np.where(np.isfinite(L), L, np.nan)
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN column: mean NaN
            mean, scale = np.nanmean(finite, axis=0), np.nanstd(finite, axis=0)
        mean = np.nan_to_num(mean)
        scale = np.where(np.isfinite(scale) & (scale > 0), scale, 1.0)
        flagged = np.flatnonzero(np.isnan(X).any(axis=0))
        return cls(offset, mean, scale, flagged)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Return ``(N, F + K)`` float64: ``X (N, F)`` transformed."""
        Z = (_logged(X, self.offset) - self.mean) / self.scale
        missing = ~np.isfinite(Z)
        return np.column_stack([np.where(missing, 0.0, Z), missing[:, self.flagged]])


def _logged(X: np.ndarray, offset: np.ndarray) -> np.ndarray:
    logged = ~np.isnan(offset)
    out = np.array(X, dtype=np.float64, copy=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        out[:, logged] = np.log(np.maximum(out[:, logged], 0.0) + offset[logged])
    return out


@dataclass(frozen=True, eq=False)
class BackgroundScore:
    """A region is background when its tree-ensemble probability is at least ``threshold``.

    Parameters
    ----------
    transform : ScoreTransform
        The fixed transform of the :data:`SCORE_FEATURES` columns.
    children_left, children_right, feature : (T, M) int
        Each tree's node arrays (scikit-learn's ``tree_`` arrays, padded to ``M`` nodes;
        ``-1`` children: a leaf).
    threshold_node : (T, M) float64
        Each node's split: a region goes left when its (float32) column is ``<=`` it.
    value : (T, M) float64
        Each node's value (a leaf's contribution to the log-odds, before the learning rate).
    init : float
        The initial log-odds.
    learning_rate : float
    threshold : float
        Probability at or above which a region is marked (``inf``: none is).

    Examples
    --------
    >>> t = ScoreTransform(np.full(20, np.nan), np.zeros(20), np.ones(20), np.zeros(0, int))
    >>> stump = dict(children_left=np.array([[1, -1, -1]]), children_right=np.array([[2, -1, -1]]),
    ...              feature=np.array([[0, -2, -2]]), threshold_node=np.array([[2.0, 0, 0]]),
    ...              value=np.array([[0.0, -3.0, 3.0]]))
    >>> score = BackgroundScore(t, **stump, init=0.0, learning_rate=1.0, threshold=0.5)
    >>> X = np.zeros((2, 20)); X[1, 0] = 3.0  # depth 0 m and 3 m
    >>> np.round(score.probability(X), 3).tolist(), score.reasons(X).tolist()
    ([0.047, 0.953], ['', 'score'])
    """

    transform: ScoreTransform
    children_left: np.ndarray
    children_right: np.ndarray
    feature: np.ndarray
    threshold_node: np.ndarray
    value: np.ndarray
    init: float
    learning_rate: float
    threshold: float

    features = SCORE_FEATURES
    units = "si"
    colour = "cartesian"

    @classmethod
    def from_gradient_boosting(
        cls, transform: ScoreTransform, model: Any, threshold: float
    ) -> BackgroundScore:
        """Export a fitted binary ``sklearn.ensemble.GradientBoostingClassifier``.

        Reads only documented attributes: ``estimators_`` (each tree's ``tree_`` arrays),
        ``init_.class_prior_`` (the prior, ``init="zero"`` not supported), ``learning_rate``.

        Examples
        --------
        >>> from sklearn.ensemble import GradientBoostingClassifier
        >>> X = np.random.default_rng(0).random((40, len(SCORE_FEATURES)))
        >>> y = (X[:, 0] > 0.5).astype(int)  # background: deeper than 0.5 m
        >>> t = ScoreTransform.fit(X)
        >>> gb = GradientBoostingClassifier(n_estimators=5, max_depth=2).fit(t(X), y)
        >>> score = BackgroundScore.from_gradient_boosting(t, gb, threshold=0.5)
        >>> bool(np.allclose(score.probability(X), gb.predict_proba(t(X))[:, 1], atol=1e-12))
        True
        """
        prior = float(model.init_.class_prior_[1])
        trees = [est.tree_ for est in model.estimators_[:, 0]]
        m = max(t.node_count for t in trees)
        arrays = {}
        for name, fill in zip(_TREE_ARRAYS, (-1, -1, -2, 0.0, 0.0), strict=True):
            out = np.full((len(trees), m), fill, dtype=np.float64 if fill == 0.0 else np.intp)
            for i, t in enumerate(trees):
                column = getattr(t, name)
                out[i, : t.node_count] = column[:, 0, 0] if name == "value" else column
            arrays[name] = out
        return cls(
            transform, arrays["children_left"], arrays["children_right"], arrays["feature"],
            arrays["threshold"], arrays["value"], init=float(np.log(prior / (1 - prior))),
            learning_rate=float(model.learning_rate), threshold=float(threshold),
        )  # fmt: skip

    def probability(self, X: np.ndarray) -> np.ndarray:
        """Return ``(N,)`` float64: each row's probability of background (``X (N, F)``).

        Examples
        --------
        >>> from sklearn.ensemble import GradientBoostingClassifier
        >>> X = np.random.default_rng(0).random((40, len(SCORE_FEATURES)))
        >>> y = (X[:, 0] > 0.5).astype(int)  # background: deeper than 0.5 m
        >>> t = ScoreTransform.fit(X)
        >>> gb = GradientBoostingClassifier(n_estimators=5, max_depth=2).fit(t(X), y)
        >>> score = BackgroundScore.from_gradient_boosting(t, gb, threshold=0.5)
        >>> score.probability(X[:3]).shape
        (3,)
        """
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != len(self.features):
            raise InputError(
                f"BackgroundScore needs rows of {len(self.features)} columns "
                f"({', '.join(self.features[:3])}, ...); got shape {X.shape}"
            )
        if len(X) == 0:
            return np.zeros(0)
        # scikit-learn's trees compare the columns as float32 against float64 thresholds
        from rgbd_rbf.features._score_kernels import compiled_leaves

        Z = self.transform(X).astype(np.float32).astype(np.float64)
        leaves = compiled_leaves(
            Z, self.children_left, self.children_right, self.feature, self.threshold_node
        )
        if leaves is None:  # trees built by hand, of other types: the numpy walk
            leaves = self._leaves(Z)
        raw = self.init + self.learning_rate * self.value.ravel()[leaves].sum(axis=1)
        return expit(raw)

    def _leaves(self, Z: np.ndarray) -> np.ndarray:
        """``(N, T)``: the leaf each row reaches in each tree, one depth level per step.

        As flat node numbers ``tree × M + node`` into the ``(T, M)`` arrays: every step is
        a few one-dimensional gathers (`_leaves_reference` walks the same nodes in two
        dimensions).
        """
        n_trees, m = self.value.shape
        offset = np.arange(n_trees, dtype=np.intp) * m
        left_of = np.where(self.children_left >= 0, self.children_left + offset[:, None], -1)
        right_of = self.children_right + offset[:, None]
        column_of = np.maximum(self.feature, 0).ravel()  # a leaf's -2: any column, unused
        left_of, right_of, split = left_of.ravel(), right_of.ravel(), self.threshold_node.ravel()
        node: np.ndarray = np.broadcast_to(offset, (len(Z), n_trees)).copy()
        row = (np.arange(len(Z), dtype=np.intp) * Z.shape[1])[:, None]
        flat = Z.ravel()
        for _ in range(m):  # a tree is never deeper than its nodes
            left = left_of[node]
            inner = left >= 0
            if not inner.any():
                break
            x = flat[row + column_of[node]]
            node = np.where(inner, np.where(x <= split[node], left, right_of[node]), node)
        return node

    def _leaves_reference(self, Z: np.ndarray) -> np.ndarray:
        """`_leaves` in two dimensions, as local node numbers (the plain reference)."""
        trees = np.arange(self.value.shape[0])
        node = np.zeros((len(Z), trees.size), dtype=np.intp)
        for _ in range(self.value.shape[1]):
            left = self.children_left[trees, node]
            inner = left >= 0
            if not inner.any():
                break
            column = np.where(inner, self.feature[trees, node], 0)
            x = np.take_along_axis(Z, column, axis=1)
            nxt = np.where(
                x <= self.threshold_node[trees, node], left, self.children_right[trees, node]
            )
            node = np.where(inner, nxt, node)
        return node

    def marks(self, X: np.ndarray) -> np.ndarray:
        """Return ``(N,)`` bool: rows whose probability is at least the threshold.

        Examples
        --------
        >>> from sklearn.ensemble import GradientBoostingClassifier
        >>> X = np.random.default_rng(0).random((40, len(SCORE_FEATURES)))
        >>> y = (X[:, 0] > 0.5).astype(int)  # background: deeper than 0.5 m
        >>> t = ScoreTransform.fit(X)
        >>> gb = GradientBoostingClassifier(n_estimators=5, max_depth=2).fit(t(X), y)
        >>> score = BackgroundScore.from_gradient_boosting(t, gb, threshold=0.5)
        >>> bool((score.marks(X) == (score.probability(X) >= 0.5)).all())
        True
        """
        return self.probability(X) >= self.threshold

    def reasons(self, X: np.ndarray) -> np.ndarray:
        """Return ``(N,)`` str: ``"score"`` for a marked row, ``""`` for an object-like one.

        Examples
        --------
        >>> from sklearn.ensemble import GradientBoostingClassifier
        >>> X = np.random.default_rng(0).random((40, len(SCORE_FEATURES)))
        >>> y = (X[:, 0] > 0.5).astype(int)  # background: deeper than 0.5 m
        >>> t = ScoreTransform.fit(X)
        >>> gb = GradientBoostingClassifier(n_estimators=5, max_depth=2).fit(t(X), y)
        >>> score = BackgroundScore.from_gradient_boosting(t, gb, threshold=0.5)
        >>> sorted(set(score.reasons(X)))
        ['', 'score']
        """
        return np.where(self.marks(X), "score", "").astype(object)

    def region_reasons(
        self, geometry: RegionGeometry, signatures: np.ndarray, pixels: np.ndarray
    ) -> np.ndarray:
        """Return ``(R,)`` str reasons of regions (see `score_features` for the inputs).

        Examples
        --------
        >>> from sklearn.ensemble import GradientBoostingClassifier
        >>> X = np.random.default_rng(0).random((40, len(SCORE_FEATURES)))
        >>> y = (X[:, 0] > 0.5).astype(int)  # background: deeper than 0.5 m
        >>> t = ScoreTransform.fit(X)
        >>> gb = GradientBoostingClassifier(n_estimators=5, max_depth=2).fit(t(X), y)
        >>> score = BackgroundScore.from_gradient_boosting(t, gb, threshold=0.5)
        >>> g = RegionGeometry(np.array([0.2, 0.9]), np.full(2, 0.5), np.full(2, 0.5),
        ...                    np.zeros(2))
        >>> score.region_reasons(g, np.full((2, 12), 0.5), np.array([0.5, 0.5])).tolist()
        ['', 'score']
        """
        return self.reasons(score_features(geometry, signatures, pixels))

    def save(self, path: str | Path) -> None:
        """Write the score to ``path`` (``.npz``, no pickle; a temporary file, then renamed).

        Examples
        --------
        >>> from sklearn.ensemble import GradientBoostingClassifier
        >>> X = np.random.default_rng(0).random((40, len(SCORE_FEATURES)))
        >>> y = (X[:, 0] > 0.5).astype(int)  # background: deeper than 0.5 m
        >>> t = ScoreTransform.fit(X)
        >>> gb = GradientBoostingClassifier(n_estimators=5, max_depth=2).fit(t(X), y)
        >>> score = BackgroundScore.from_gradient_boosting(t, gb, threshold=0.5)
        >>> import tempfile, pathlib
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     score.save(pathlib.Path(tmp) / "score.npz")
        ...     back = BackgroundScore.load(pathlib.Path(tmp) / "score.npz")
        >>> bool((back.probability(X) == score.probability(X)).all())
        True
        """
        path = Path(path)
        header = {
            "format": FORMAT, "version": FORMAT_VERSION, "features": list(self.features),
            "units": self.units, "colour": self.colour, "init": self.init,
            "learning_rate": self.learning_rate, "threshold": self.threshold,
        }  # fmt: skip
        arrays = {name: getattr(self, _field(name)) for name in _TREE_ARRAYS}
        t = self.transform
        tmp = path.with_name(path.name + ".tmp")
        with tmp.open("wb") as f:
            np.savez_compressed(
                f, header=np.array(json.dumps(header)), offset=t.offset, mean=t.mean,
                scale=t.scale, flagged=t.flagged, **arrays,
            )  # fmt: skip
        tmp.replace(path)

    @classmethod
    def load(cls, path: str | Path) -> BackgroundScore:
        """Read a score written by `save`; a damaged file raises `ModelFileError`.

        Examples
        --------
        >>> BackgroundScore.load("no_such_score.npz")  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        rgbd_rbf.errors.ModelFileError: no_such_score.npz: cannot read the background score ...
        """
        path = Path(path)
        try:
            # our own handle: numpy leaves its own open when the archive is damaged
            with path.open("rb") as f, np.load(f, allow_pickle=False) as data:
                header = json.loads(str(data["header"]))
                arrays = {name: np.array(data[name]) for name in data.files if name != "header"}
            return cls._from_parts(header, arrays)
        except FileNotFoundError as err:
            problem = f"cannot read the background score ({err.strerror})"
            raise ModelFileError(path, problem) from err
        except (OSError, ValueError, KeyError, TypeError, zipfile.BadZipFile) as err:
            raise ModelFileError(path, f"not a valid background score file ({err})") from err

    @classmethod
    def _from_parts(cls, header: dict[str, Any], arrays: dict[str, np.ndarray]) -> BackgroundScore:
        if header.get("format") != FORMAT or header.get("version") != FORMAT_VERSION:
            raise ValueError(f"format {header.get('format')!r} version {header.get('version')!r}")
        if tuple(header["features"]) != SCORE_FEATURES:
            raise ValueError("its feature columns are not this version's")
        n = len(SCORE_FEATURES)
        transform = ScoreTransform(
            _shaped(arrays, "offset", (n,), np.float64), _shaped(arrays, "mean", (n,), np.float64),
            _shaped(arrays, "scale", (n,), np.float64), arrays["flagged"].astype(np.intp),
        )  # fmt: skip
        shape = arrays["value"].shape
        nodes = {_field(k): _shaped(arrays, k, shape, _dtype(k)) for k in _TREE_ARRAYS}
        _check_trees(nodes, n + transform.flagged.size)
        return cls(
            transform, **nodes, init=float(header["init"]),
            learning_rate=float(header["learning_rate"]), threshold=float(header["threshold"]),
        )  # fmt: skip


def _field(name: str) -> str:
    return "threshold_node" if name == "threshold" else name


def _dtype(name: str) -> Any:
    return np.float64 if name in ("threshold", "value") else np.intp


def _shaped(
    arrays: dict[str, np.ndarray], name: str, shape: tuple[int, ...], dtype: Any
) -> np.ndarray:
    a = arrays[name]
    if a.shape != shape:
        raise ValueError(f"array {name!r} has shape {a.shape}, expected {shape}")
    return a.astype(dtype)


def _check_trees(nodes: dict[str, np.ndarray], width: int) -> None:
    """Children inside their tree, features inside the transformed columns."""
    m = nodes["value"].shape[1]
    left, right, feature = nodes["children_left"], nodes["children_right"], nodes["feature"]
    inner = left >= 0
    bad = (left >= m) | (right >= m) | (inner & ((right < 0) | (feature < 0) | (feature >= width)))
    if bad.any() or not np.isfinite(nodes["value"]).all():
        raise ValueError("its tree arrays are inconsistent")


@functools.cache
def default_background_score() -> BackgroundScore | None:
    """Return the shipped background score (read once), or None when none is shipped.

    `rgbd_rbf.recognition.FrameRecognizer` uses it in the convexity mode when no
    ``background_rule`` is given and the model's signatures are in its units and colour.

    Examples
    --------
    >>> score = default_background_score()
    >>> score is None or score.features == SCORE_FEATURES
    True
    """
    if not DEFAULT_SCORE_FILE.is_file():
        return None
    return BackgroundScore.load(DEFAULT_SCORE_FILE)
