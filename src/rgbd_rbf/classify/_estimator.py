"""`RBFSetClassifier`: independent RBF networks per class and feature group (paper §V-B)."""

from __future__ import annotations

import copy
from typing import Any, ClassVar

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import validate_data

from ..errors import InputError
from ._labels import check_label_kinds, new_classes
from ._params import Options, sklearn_constraints
from ._prediction_methods import PredictionMethods
from ._presets import PRESETS
from ._state import ClassifierState
from ._training import Trainer, check_groups

__all__ = ["RBFSetClassifier"]


# scikit-learn ships no type information: its base classes are Any to mypy (unavoidable)
class RBFSetClassifier(PredictionMethods, ClassifierMixin, BaseEstimator):  # type: ignore[misc, unused-ignore]
    """Label-set classifier of Gholami Shahbandi & Lucidarme: one RBF network per class and group.

    For each class and each feature group (by default the four 3-column blocks of the
    signature: size, variance of mass, mean colour, colour variance) a `GaussianRBFNetwork`
    is trained with Bugmann's algorithm on that class's samples only (no negative examples),
    its width set by eq. (5). An object gets a class's label when *every* group's network of
    that class answers ≥ 0.5 (Algorithm 2), so it gets 0, 1 or several labels.

    Defaults are Table III's 2nd configuration: ``RBFSetClassifier()`` is the paper's
    classifier, raw units, no scaling. Every option beyond the paper is a parameter whose
    default is the paper's choice. For views never seen in training (a new camera
    elevation) use the named preset ``RBFSetClassifier.from_preset("robust")`` (see
    `rgbd_rbf.classify.PRESETS`; ``"paper"`` gives the defaults): the log of the size,
    variance-of-mass and colour-variance columns, the seven scale-free form cues as a fifth
    group (``form_cues=True``), one global standardization frozen at the first fit with the
    groups weighed (size 0.5, variance of mass 2, mean colour 2, form 0.25), each
    class measured by the summed group distance to the nearest of 64 of its
    training samples kept beside the nodes (``membership="exemplars"``), one distance
    threshold for every class calibrated for 99 % coverage on held-out calibration groups
    (``calibration="global"``),
    the relative rule with margin 1.1 (a label 1.1 times further out than the best class's
    is dropped), and a novelty test (``novelty="nearest-exemplar"``, 99 % of held-out known
    objects kept, bounded by the unknown objects it accepts: an object far from every
    class's samples is unknown); chosen by nested validation, ``benchmarks/select_robust.py``
    to ``benchmarks/select_robust13.py``. The
    networks stay independent per class, trained on their own class only (in that preset
    they do not enter the sets).

    Parameters
    ----------
    sigma_coef : float, default 2.1
        Coefficient on eq. (5)'s width, > 0.
    groups : "auto", list of lists of int, or dict name -> list of int, default "auto"
        Columns of X seen by each group's networks; every column used exactly once.
        ``"auto"``: the four signature blocks ``size, mass, colour_mean, colour_var`` when X
        has 12 columns, else one group ``"all"``.
    tolerance : float, default 0.15
        Algorithm 1: absolute errors below this change nothing.
    epochs : int, default 5
    learning_rate : float, default 0.51
        Step of the weight update, eq. (4).
    threshold : float, default 0.5
        A node is updated when closer than ``threshold × sigma``, else one is recruited.
    centre_mix : float, default 0.2
        Fraction of the way a centre moves toward the point, eq. (3).
    normalized : bool, default False
        Bugmann's normalised output instead of eq. (1) (the paper's numbers use eq. (1)).
    sigma_single : float or None, default None
        Width (units of the group's columns) for a class with a single distinct sample in a
        group, where eq. (5) is undefined. ``None``: eq. (5) applied to all the samples of
        that group passed to the same ``fit``/``partial_fit`` call (every class pooled); if
        those are a single distinct point too, an `InputError` is raised.
    shuffle : bool, default False
        Show each network's points in a new random order each epoch (default: as given).
    random_state : int, RandomState or None, default None
        Seed of the shuffling.
    outlier_label : label or None, default None
        `predict` returns this label for objects whose best score is below 0.5 (objects that
        Algorithm 2 gives no label); ``None`` always returns the best class. (With the
        options below: objects whose label set is empty.)
    shape_transform : None, "log", "log-var", "log-positive" or "log-skew", default None
        ``"log"``: ``ln(max(x, 1e-12))`` of the columns of the groups named ``size`` and
        ``mass`` (positive, spread over decades) before anything else; ``"log-var"``: of
        the ``colour_var`` group's columns too; ``"log-positive"``: of every column whose
        values are all > 0 in the first fit's samples (fitted, stored in ``log_columns_``);
        ``"log-skew"``: of every such column whose log is less skewed than the column on
        the first fit's samples (fitted and stored the same way).
    scaling : None, "standard" or "class", default None
        ``"standard"``: each column minus its mean over the first fit's samples, divided by
        its standard deviation; frozen at the first ``fit``/``partial_fit`` so that classes
        added later do not move the others. ``"class"``: each class's columns scaled by that
        class's own mean and spread, i.e. per-axis (diagonal) widths of its Gaussians, the
        anisotropic extension the paper names as future work (§VII).
    group_scale : None or dict of group name -> float > 0, default None
        With ``scaling="standard"``: multiply the standardised columns of each named group
        by its weight (e.g. ``{"colour_mean": 2.0}``), folded into the frozen scaling. Every
        distance within the group (nodes, eq. (5)'s width, exemplars, novelty) grows by the
        weight, so the group counts that much more in the summed group distances of the
        distance combines. ``None``: every group as standardised.
    sigma_rule : "max-nn" or "median-nn", default "max-nn"
        Eq. (5)'s largest nearest-neighbour distance, or the median one.
    combine : {"and", "product", "mean", "sum-distance", "sum-centre-distance"}, default "and"
        How a class's groups combine. ``"and"``: Algorithm 2 (scores = minimum output);
        ``"product"``: geometric mean of the outputs; ``"mean"``: their mean;
        ``"sum-distance"``: sum over groups of ``sigma sqrt(-2 ln y)`` (eq. (1) read as a
        distance); ``"sum-centre-distance"``: sum of the distances to the nearest node
        centre of each group's network. Uncalibrated, the output combines accept at ≥ 0.5 and
        the distance combines at ``sum_g sigma_g sqrt(2 ln 2)``.
    coverage : float in (0, 1) or None, default None
        Calibrated coverage: choose each class's acceptance threshold so that its sets hold
        the true label of a fraction ``coverage`` of held-out objects (see Notes).
    calibration : "pooled", "class" or "global", default "pooled"
        ``"pooled"``: each class's calibration scores are divided by their 90th percentile,
        one threshold is taken on the pooled normalised scores of the *first* fit's classes
        (frozen afterwards), and class ``k`` accepts at that threshold × its own scale.
        ``"class"``: each class's own conformal quantile; a class with too few calibration
        scores (``ceil((n + 1) coverage) > n``) borrows the pooled threshold and is flagged in
        ``coverage_exact_``.
        ``"global"``: one threshold, the conformal quantile of the pooled *raw* calibration
        scores of the first fit's classes (frozen afterwards), the same distance for every
        class: the best class stays the nearest one (no class scale reorders them), and the
        threshold acts as a class-free novelty test while the relative rule decides among
        the classes. A class added later accepts at the same frozen distance.
    calibration_folds : int ≥ 2, default 5
        Cross-fitting folds per class (whole calibration groups per fold).
    group_weights : None or "calibrated", default None
        ``"calibrated"`` (distance combines with ``coverage`` only): each group's distance
        is divided by its 90th percentile on the class's calibration objects.
    relative_margin : None, float ≥ 1 or "auto", default None
        The relative rule (not in the paper): a class is kept only when its normalised
        nonconformity ``r_c = nonconformity_c / thresholds_c`` is also within
        ``relative_margin × min_k r_k`` (the best class's). ``"auto"`` (needs ``coverage``):
        the margin is the conformal 99 % quantile of ``r_c / min_k r_k`` over the
        cross-fitted calibration samples (see Notes), frozen at the first fit. ``None``: off
        (the paper). With the margin, a set depends on which other classes exist.
    novelty : None, "nearest-node" or "nearest-exemplar", default None
        A novelty test kept apart from class membership (needs ``coverage``).
        ``"nearest-node"``: an object's novelty (`novelty_score`) is, per feature group,
        its distance to the nearest node centre of *any* class's network of that group,
        summed over the groups (model space: after the log and global scaling). An object
        whose novelty exceeds ``novelty_threshold_`` gets the empty set whatever its class
        scores; an extrapolated view of a known class that is still near some training node
        keeps its labels. ``"nearest-exemplar"`` (needs ``exemplars``): the novelty is the
        distance to the nearest exemplar of any class (summed group distances): an object
        far from every class's kept samples is unknown. ``None``: no such test (the sets
        are exactly those without it).
    novelty_coverage : float in (0, 1), default 0.95
        With ``novelty``: the threshold is the split-conformal quantile of the cross-fitted
        novelty of the first fit's calibration objects (each scored against its own class's
        networks trained without its calibration group and every other class's networks),
        so that about this fraction of known objects is kept. Frozen at the first fit: a
        class added by `partial_fit` adds its nodes to the pool, not a new threshold.
    novelty_accept : None or float in (0, 1), default None
        With ``novelty``: also bound the threshold by the unknown objects it would accept.
        Each class of the first fit plays the unknown in turn: its samples' novelty against
        the *other* classes only (their nodes or exemplars never saw them). The threshold
        becomes the smaller of the conformal one and the ``novelty_accept`` quantile of
        those novelties (each class weighing the same), so that about this fraction of a
        class never trained on keeps a label. ``None``: the conformal threshold alone.
        Without ``novelty`` it has no effect (as ``novelty_coverage``).
    novelty_scale : None or "class", default None
        With ``novelty="nearest-exemplar"``: ``"class"`` divides each class's
        nearest-exemplar distance by its calibration scale (``calibration_scale_``, the 90th
        percentile of the class's own cross-fitted distances) before the novelty takes the
        smallest over the classes, and its threshold (conformal and ``novelty_accept``
        bound) is taken on these scaled distances. "Far from every class" is then measured
        in each class's own spread: a class whose training views vary much (several
        physical boxes, several elevations) reaches further than a compact one. ``None``:
        one distance for every class.
    novelty_metric : {"sum", "euclidean"}, default "sum"
        With ``novelty="nearest-exemplar"`` (and ``novelty_scale=None``): how the distance
        to the nearest exemplar is measured for the novelty test. ``"sum"``: the sum over
        the groups of each group's norm (the units of membership); ``"euclidean"``: one
        norm over every model-space column, as a nearest-neighbour search measures it (a
        view far in one group but near in the rest stays nearer). Membership is unchanged.
    exemplars : None, int ≥ 1 or "all", default None
        Keep at most this many training samples of each class beside its nodes (chosen by
        farthest-point sampling in model space, `rgbd_rbf.rbf.exemplars`): memory at most
        ``exemplars × n_features × 8`` bytes per class (24 kB per class for 256 exemplars
        of the 12-number signature). ``"all"``: every training sample of the class
        (``n_k × F × 8`` bytes: 96 B per sample of the signature, 152 B with the form
        cues). Fixed at the class's first training: `partial_fit` adds the exemplars of
        new classes only. ``None``: none kept (the paper).
    membership : {"nodes", "exemplars", "nodes-or-exemplars"}, default "nodes"
        What a class's nonconformity measures (with ``exemplars``;
        ``combine="sum-centre-distance"``, no group weights, no class frame): the summed
        group distance to its nodes, to its nearest exemplar, or the smaller of the two (a
        view near one of the class's samples but far from its nodes keeps the class).
        Calibrated the same way (cross-fitted: a held-out group is scored against the
        exemplars of the fold that never saw it).
    cascade : bool, default False
        `predict` picks, among the labels of the set, the class of the nearest exemplar
        (needs ``exemplars``): the set as a pre-classifier of an exact nearest-sample stage
        (the paper's Conclusion). An empty set gives the nearest exemplar's class (or
        ``outlier_label``).
    form_cues : bool, default False
        Append seven scale-free form cues computed from the signature's own size and
        variance-of-mass blocks (box side ratios, eigenvalue ratios, fill ratios; see
        `rgbd_rbf.classify.FORM_CUE_NAMES`) as a fifth feature group ``"form"`` with its
        own networks, before the log and the scaling (needs the 12-column signature).
        They do not change with an object's size or colour: cues shared by other
        instances of a category. The model columns are then ``n_features_in_ + 7``
        (``exemplars_``, ``input_shift_``, ``groups_`` count them).

    Attributes
    ----------
    state_ : ClassifierState
        Everything the fit learned, one `ClassModel` per class (networks, frame, group
        weights, threshold, calibration) and what the classes share; the attributes below
        are read-only views of it.
    classes_ : (n_classes,) array
        Sorted labels; the columns of every output follow this order.
    sigma_ : (n_classes, n_groups) float64
        Width of each network, units of the group's columns (the paper's Table II).
    n_nodes_ : (n_classes, n_groups) int64
        Hidden nodes of each network.
    groups_ : list of (n_columns_g,) int64 arrays
        Columns of each group.
    group_names_ : list of str
    networks_ : list of lists of GaussianRBFNetwork
        ``networks_[k][g]``: network of class ``classes_[k]`` and group ``g``.
    n_features_in_ : int
    thresholds_ : (n_classes,) float64
        Acceptance threshold on `nonconformity` (used unless the paper's uncalibrated
        output test applies).
    input_shift_, input_scale_ : (n_features,) float64
        Frozen global scaling (0 and 1 without ``scaling="standard"``).
    class_shift_, class_scale_ : (n_classes, n_features) float64
        Per-class frames of ``scaling="class"`` (0 and 1 otherwise).
    group_weights_ : (n_classes, n_groups) float64
    calibration_scale_ : (n_classes,) float64
        Each class's 90th-percentile calibration score (1 when uncalibrated).
    coverage_exact_ : (n_classes,) bool
        Whether the class's threshold is the finite-sample conformal rank.
    n_calibration_ : (n_classes,) int64
        Number of cross-fitted calibration scores of each class.
    pooled_threshold_ : float
        Pooled normalised threshold of the first fit (NaN when uncalibrated).
    relative_margin_ : float
        Margin of the relative rule (``inf`` when ``relative_margin=None``), frozen at the
        first fit.
    log_columns_ : (m,) int64
        Columns whose log is taken first (``shape_transform="log"``).
    novelty_threshold_ : float
        Frozen threshold on `novelty_score` (NaN with ``novelty=None``).
    exemplars_ : list of (m_k, n_features) float64
        Each class's kept samples in model space (``(0, n_features)`` without
        ``exemplars``).
    n_exemplars_ : (n_classes,) int64

    Notes
    -----
    `decision_function` combines a class's groups by the minimum of their outputs, so that
    ``predict_set(X) == (decision_function(X) >= 0.5)`` is exactly Algorithm 2 (the minimum is
    ≥ 0.5 exactly when every output is); `predict` takes the class of largest combined score
    (the paper's analog mode). The scores are raw network outputs, not probabilities.

    Calibrated coverage (its guarantee and its limits) and the relative rule are explained
    in the notes of `rgbd_rbf.classify`.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.array([[0.0, 0.0], [0.2, 0.0], [5.0, 5.0], [5.2, 5.0]])
    >>> clf = RBFSetClassifier().fit(X, ["cup", "cup", "box", "box"])
    >>> clf.classes_.tolist(), clf.n_nodes_.tolist()
    (['box', 'cup'], [[2], [2]])
    >>> clf.predict_set([[0.1, 0.0], [2.5, 2.5]]).tolist()
    [[False, True], [False, False]]
    >>> clf.predict([[0.1, 0.0]]).tolist()
    ['cup']
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = sklearn_constraints()

    def __init__(
        self,
        *,
        sigma_coef: float = 2.1,
        groups: Any = "auto",
        tolerance: float = 0.15,
        epochs: int = 5,
        learning_rate: float = 0.51,
        threshold: float = 0.5,
        centre_mix: float = 0.2,
        normalized: bool = False,
        sigma_single: float | None = None,
        shuffle: bool = False,
        random_state: Any = None,
        outlier_label: Any = None,
        shape_transform: str | None = None,
        scaling: str | None = None,
        group_scale: dict[str, float] | None = None,
        sigma_rule: str = "max-nn",
        combine: str = "and",
        coverage: float | None = None,
        calibration: str = "pooled",
        calibration_folds: int = 5,
        group_weights: str | None = None,
        relative_margin: float | str | None = None,
        novelty: str | None = None,
        novelty_coverage: float = 0.95,
        novelty_accept: float | None = None,
        novelty_scale: str | None = None,
        novelty_metric: str = "sum",
        exemplars: int | None = None,
        membership: str = "nodes",
        cascade: bool = False,
        form_cues: bool = False,
    ) -> None:
        self.sigma_coef = sigma_coef
        self.groups = groups
        self.tolerance = tolerance
        self.epochs = epochs
        self.learning_rate = learning_rate
        self.threshold = threshold
        self.centre_mix = centre_mix
        self.normalized = normalized
        self.sigma_single = sigma_single
        self.shuffle = shuffle
        self.random_state = random_state
        self.outlier_label = outlier_label
        self.shape_transform = shape_transform
        self.scaling = scaling
        self.group_scale = group_scale
        self.sigma_rule = sigma_rule
        self.combine = combine
        self.coverage = coverage
        self.calibration = calibration
        self.calibration_folds = calibration_folds
        self.group_weights = group_weights
        self.relative_margin = relative_margin
        self.novelty = novelty
        self.novelty_coverage = novelty_coverage
        self.novelty_accept = novelty_accept
        self.novelty_scale = novelty_scale
        self.novelty_metric = novelty_metric
        self.exemplars = exemplars
        self.membership = membership
        self.cascade = cascade
        self.form_cues = form_cues

    @classmethod
    def from_preset(cls, name: str, **overrides: Any) -> RBFSetClassifier:
        """Return a classifier configured by a named preset of `PRESETS`, with overrides.

        ``"paper"`` is Table III's configuration (the same as ``RBFSetClassifier()``);
        ``"robust"`` is the configuration chosen for views never seen in training.

        Examples
        --------
        >>> RBFSetClassifier.from_preset("robust").combine
        'sum-centre-distance'
        >>> RBFSetClassifier.from_preset("paper", sigma_coef=1.0).sigma_coef
        1.0
        """
        if name not in PRESETS:
            raise InputError(f"preset must be one of {sorted(PRESETS)}; got {name!r}")
        # a copy: the preset holds a dict (group_scale) that the estimator must not share
        return cls(**copy.deepcopy({**PRESETS[name], **overrides}))

    def fit(self, X: Any, y: Any, groups: Any = None) -> RBFSetClassifier:
        """Train one network per class and feature group, each on that class's samples only.

        Parameters
        ----------
        X : (n_samples, n_features) array-like of float
            Finite feature vectors (e.g. 12-number signatures), raw units.
        y : (n_samples,) array-like
            Labels, all strings or all numbers.
        groups : (n_samples,) array-like or None, default None
            Calibration group of each sample (video, scene, physical object, block of
            frames), used only with ``coverage``: cross-fitting holds out whole groups.
            ``None``: contiguous blocks of samples in the order given.

        Returns
        -------
        self : RBFSetClassifier

        Examples
        --------
        >>> import numpy as np
        >>> clf = RBFSetClassifier().fit(np.arange(24.0).reshape(2, 12), [0, 1])
        >>> clf.group_names_, clf.sigma_.shape
        (['size', 'mass', 'colour_mean', 'colour_var'], (2, 4))
        """
        return self._train(X, y, None, groups, first=True)

    def partial_fit(
        self, X: Any, y: Any, classes: Any = None, groups: Any = None
    ) -> RBFSetClassifier:
        """Train the classes of ``y`` only: new ones from scratch, known ones further.

        Bugmann's algorithm run online. A class not known yet gets new networks (sigma by
        eq. (5) on these samples); a known class's networks continue Algorithm 1 from their
        nodes, sigma kept, and keep their calibrated threshold (recalibrate by fitting
        again); every other class's networks are left exactly as they are (bit-identical),
        so adding a class later never changes the other classes.

        Parameters
        ----------
        X : (n_samples, n_features) array-like of float
            Samples of the new classes (same columns as before).
        y : (n_samples,) array-like
            Their labels, of the same kind (strings or numbers) as the known classes.
        classes : array-like or None, default None
            Labels this call trains (default: those in ``y``); each must have samples in ``y``.
        groups : (n_samples,) array-like or None, default None
            Calibration groups of the new classes' samples (see `fit`).

        Returns
        -------
        self : RBFSetClassifier

        Examples
        --------
        >>> import numpy as np
        >>> clf = RBFSetClassifier().fit([[0.0], [0.1]], ["cup", "cup"])
        >>> clf.partial_fit([[5.0], [5.1]], ["box", "box"]).classes_.tolist()
        ['box', 'cup']
        """
        return self._train(X, y, classes, groups, first="state_" not in vars(self))

    def _train(self, X: Any, y: Any, classes: Any, groups: Any, *, first: bool) -> RBFSetClassifier:
        """Check the input once, then add (or train further) the classes through a `Trainer`."""
        if first:
            self._validate_params()
        check_label_kinds(y)
        X, y = validate_data(self, X, y, dtype=np.float64, reset=first)
        check_classification_targets(y)
        wanted = new_classes(y, classes, None if first else self.state_.classes)
        groups = check_groups(groups, len(y))
        if first:  # a new state: groups resolved, the global scaling frozen on these samples
            options = Options.from_params(self.get_params(deep=False), validated=True)
            state = ClassifierState.empty(options, X.shape[1])
            Trainer(options, state).freeze_inputs(X)
        else:
            options, state = self._options(), self.state_
        Trainer(options, state).add_classes(X, y, wanted, groups)
        self.state_ = state
        return self

    @classmethod
    def from_state(cls, state: ClassifierState, **params: Any) -> RBFSetClassifier:
        """Return a fitted classifier of parameters ``params`` whose learned state is ``state``.

        How a saved model (`rgbd_rbf.load_model`) or classes trained apart
        (`rgbd_rbf.models.parallel.merge_class_models`) become an estimator again.

        Raises
        ------
        InputError
            Parameters out of range or without meaning together.

        Examples
        --------
        >>> clf = RBFSetClassifier(sigma_coef=1.0).fit([[0.0], [1.0]], ["a", "a"])
        >>> again = RBFSetClassifier.from_state(clf.state_, sigma_coef=1.0)
        >>> again.predict([[0.5]]).tolist(), again.n_features_in_
        (['a'], 1)
        """
        model = cls(**params)
        model._validate_params()
        Options.from_params(model.get_params(deep=False), validated=True)
        model.state_ = state
        model.n_features_in_ = state.n_inputs
        return model
