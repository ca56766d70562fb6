"""The parameters of `RBFSetClassifier` and every rule about them, in one place.

`PARAMETER_RULES` declares each parameter's range once, in scikit-learn's vocabulary
(`Range` ~ ``Interval``, a frozenset of strings ~ ``StrOptions``, ``"boolean"``,
``"random_state"``, ``None`` or a type) but without importing scikit-learn, so that a saved
model is read and checked without it (`check_parameters`); the estimator hands the same
table to scikit-learn's own validation (`sklearn_constraints`). `Options` is a validated,
read-only copy of the parameters that also answers the questions the rest of the package
asks about them (which combinations mean nothing, which options couple the classes, how a
network is built).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from numbers import Integral, Real
from typing import Any

import numpy as np

from ..errors import InputError
from ..rbf import SIGMA_RULES, GaussianRBFNetwork
from ._scores import COMBINES, DISTANCE_COMBINES, OUTPUT_COMBINES

__all__ = [
    "MEMBERSHIPS",
    "NOVELTIES",
    "PARAMETER_RULES",
    "SHAPE_TRANSFORMS",
    "Options",
    "Range",
    "check_parameters",
    "random_state",
    "sklearn_constraints",
]


@dataclass(frozen=True)
class Range:
    """Numbers of one kind between two bounds (scikit-learn's ``Interval``).

    ``closed``: which bounds belong to the range, ``"left"``, ``"right"``, ``"both"`` or
    ``"neither"``; a bound of None is infinite (so ``inf`` is out of ``[0, None)``). NaN is
    never in a range.

    Examples
    --------
    >>> Range(Real, 0, None, "neither").holds(0.5), Range(Integral, 1, None, "left").holds(1.5)
    (True, False)
    """

    kind: type
    low: float | None
    high: float | None
    closed: str

    def holds(self, value: Any) -> bool:
        """Tell whether ``value`` is a number of this kind inside the range."""
        if not isinstance(value, self.kind):
            return False
        number: Any = value  # a Real or an Integral (the check above; mypy sees an object)
        if not isinstance(number, Integral) and math.isnan(number):
            return False
        # an absent bound is an infinite one, in or out as ``closed`` says (scikit-learn's)
        low = -math.inf if self.low is None else self.low
        high = math.inf if self.high is None else self.high
        above: bool = number >= low if self.closed in ("left", "both") else number > low
        below: bool = number <= high if self.closed in ("right", "both") else number < high
        return above and below

    def __str__(self) -> str:
        kind = "an int" if self.kind is Integral else "a float"
        left = "[" if self.closed in ("left", "both") else "("
        right = "]" if self.closed in ("right", "both") else ")"
        low = "-inf" if self.low is None else self.low
        high = "inf" if self.high is None else self.high
        return f"{kind} in the range {left}{low}, {high}{right}"


_SEED = Range(Integral, 0, 2**32 - 1, "both")

# The per-column transforms in front of the networks (see `_transform`).
SHAPE_TRANSFORMS = ("log", "log-var", "log-positive", "log-skew")
# What a class's nonconformity measures: distance to its nodes, to its nearest exemplar
# (a kept training sample), or the smaller of the two.
MEMBERSHIPS = ("nodes", "exemplars", "nodes-or-exemplars")
NOVELTIES = ("nearest-node", "nearest-exemplar")
# How the nearest-exemplar novelty measures a distance: the sum of the groups' norms (the
# units of the class distances) or one Euclidean norm over every model-space column.
NOVELTY_METRICS = ("sum", "euclidean")

PARAMETER_RULES: dict[str, list[Any]] = {
    "sigma_coef": [Range(Real, 0, None, "neither")],
    "groups": [frozenset({"auto"}), list, tuple, dict],
    "tolerance": [Range(Real, 0, None, "left")],
    "epochs": [Range(Integral, 1, None, "left")],
    "learning_rate": [Range(Real, 0, None, "left")],
    "threshold": [Range(Real, 0, None, "left")],
    "centre_mix": [Range(Real, 0, 1, "both")],
    "normalized": ["boolean"],
    "sigma_single": [None, Range(Real, 0, None, "neither")],
    "shuffle": ["boolean"],
    "random_state": ["random_state"],
    "outlier_label": [None, Real, str],
    "shape_transform": [None, frozenset(SHAPE_TRANSFORMS)],
    "scaling": [None, frozenset({"standard", "class"})],
    "group_scale": [None, dict],
    "sigma_rule": [frozenset(SIGMA_RULES)],
    "combine": [frozenset(COMBINES)],
    "coverage": [None, Range(Real, 0, 1, "neither")],
    "calibration": [frozenset({"pooled", "class", "global"})],
    "calibration_folds": [Range(Integral, 2, None, "left")],
    "group_weights": [None, frozenset({"calibrated"})],
    "relative_margin": [None, Range(Real, 1, None, "left"), frozenset({"auto"})],
    "novelty": [None, frozenset(NOVELTIES)],
    "novelty_coverage": [Range(Real, 0, 1, "neither")],
    "novelty_accept": [None, Range(Real, 0, 1, "neither")],
    "novelty_scale": [None, frozenset({"class"})],
    "novelty_metric": [frozenset(NOVELTY_METRICS)],
    "exemplars": [None, Range(Integral, 1, None, "left"), frozenset({"all"})],
    "membership": [frozenset(MEMBERSHIPS)],
    "cascade": ["boolean"],
    "form_cues": ["boolean"],
}


def _holds(rule: Any, value: Any) -> bool:
    """Tell whether ``value`` satisfies one entry of a `PARAMETER_RULES` list."""
    if rule is None:
        return value is None
    if isinstance(rule, Range):
        return rule.holds(value)
    if isinstance(rule, frozenset):
        return isinstance(value, str) and value in rule
    if rule == "boolean":
        return isinstance(value, bool | np.bool_)
    if rule == "random_state":
        return value is None or _SEED.holds(value) or isinstance(value, np.random.RandomState)
    return isinstance(value, rule)


def _described(rule: Any) -> str:
    if rule is None:
        return "None"
    if isinstance(rule, frozenset):
        return f"a str among {sorted(rule)}"
    if rule in ("boolean", "random_state"):
        return {"boolean": "a bool", "random_state": f"{_SEED}, a RandomState or None"}[rule]
    return str(rule) if isinstance(rule, Range) else f"an instance of {rule.__name__!r}"


def check_parameters(params: Mapping[str, Any]) -> None:
    """Raise `InputError` for a parameter outside its `PARAMETER_RULES` (unknown ones pass).

    The same rules scikit-learn applies in ``RBFSetClassifier._validate_params``, checked
    without importing it (reading a model file for prediction).

    Examples
    --------
    >>> check_parameters({"combine": "and", "epochs": 2})
    >>> try:
    ...     check_parameters({"epochs": 0})
    ... except ValueError as err:
    ...     print(err)
    The 'epochs' parameter of RBFSetClassifier must be an int in the range [1, inf). Got 0 instead.
    """
    for name, value in params.items():
        rules = PARAMETER_RULES.get(name)
        if rules is not None and not any(_holds(rule, value) for rule in rules):
            allowed = [_described(rule) for rule in rules]
            text = (
                allowed[0] if len(allowed) == 1 else ", ".join(allowed[:-1]) + " or " + allowed[-1]
            )
            raise InputError(
                f"The {name!r} parameter of RBFSetClassifier must be {text}. Got {value!r} instead."
            )


def sklearn_constraints() -> dict[str, list[Any]]:
    """Return `PARAMETER_RULES` as scikit-learn's ``_parameter_constraints`` (imports it).

    Examples
    --------
    >>> sklearn_constraints()["combine"][0].options == set(PARAMETER_RULES["combine"][0])
    True
    """
    from sklearn.utils._param_validation import Interval, StrOptions

    def translated(rule: Any) -> Any:
        if isinstance(rule, Range):
            return Interval(rule.kind, rule.low, rule.high, closed=rule.closed)
        return StrOptions(set(rule)) if isinstance(rule, frozenset) else rule

    return {name: [translated(r) for r in rules] for name, rules in PARAMETER_RULES.items()}


def random_state(seed: Any) -> np.random.RandomState:
    """Return the RandomState of a ``random_state`` parameter, as scikit-learn's estimators do.

    None: numpy's global RandomState; an int: a new RandomState seeded with it; a
    RandomState: itself. (scikit-learn's ``check_random_state``, here so that reading a saved
    model needs no scikit-learn; `Options` has checked the value.)

    Examples
    --------
    >>> random_state(0).randint(100) == np.random.RandomState(0).randint(100)
    True
    >>> random_state(None) is np.random.mtrand._rand
    True
    """
    if seed is None or seed is np.random:
        return np.random.mtrand._rand
    if isinstance(seed, np.random.RandomState):
        return seed
    if isinstance(seed, Integral):
        return np.random.RandomState(int(seed))
    raise InputError(f"random_state must be None, an int or a RandomState; got {seed!r}")


_SHARED_ARRAYS = (
    "log_columns", "input_shift", "input_scale", "pooled_threshold", "pooled_exact",
    "relative_margin", "novelty_threshold", "form_cues",
)  # fmt: skip


def _same_list(a: list[np.ndarray], b: list[np.ndarray]) -> bool:
    return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


# Why each coupling option makes a class's result depend on the others (see `coupled`).
_COUPLING_REASONS = (
    "shuffle draws one seed sequence for all networks; coverage pools every class's "
    "calibration scores; scaling='standard' uses all samples; novelty pools every class's "
    "nodes"
)


@dataclass(frozen=True, eq=False)
class Options:
    """The parameters of one `RBFSetClassifier`, checked (see its docstring for each).

    Build it with `from_params`, which applies `PARAMETER_RULES` and `check`; the
    fields are then read-only.

    Examples
    --------
    >>> opts = Options.from_params({"combine": "sum-distance", "coverage": 0.9})
    >>> opts.combine, opts.coupled(), opts.is_output_test
    ('sum-distance', ['coverage'], False)
    """

    sigma_coef: float = 2.1
    groups: Any = "auto"
    tolerance: float = 0.15
    epochs: int = 5
    learning_rate: float = 0.51
    threshold: float = 0.5
    centre_mix: float = 0.2
    normalized: bool = False
    sigma_single: float | None = None
    shuffle: bool = False
    random_state: Any = None
    outlier_label: Any = None
    shape_transform: str | None = None
    scaling: str | None = None
    group_scale: dict[str, float] | None = None
    sigma_rule: str = "max-nn"
    combine: str = "and"
    coverage: float | None = None
    calibration: str = "pooled"
    calibration_folds: int = 5
    group_weights: str | None = None
    relative_margin: float | str | None = None
    novelty: str | None = None
    novelty_coverage: float = 0.95
    novelty_accept: float | None = None
    novelty_scale: str | None = None
    novelty_metric: str = "sum"
    exemplars: int | str | None = None
    membership: str = "nodes"
    cascade: bool = False
    form_cues: bool = False

    @classmethod
    def from_params(cls, params: Mapping[str, Any], *, validated: bool = False) -> Options:
        """Return the checked options of ``params`` (the estimator's ``get_params()``).

        Parameters
        ----------
        params : mapping
            Parameter names and values; absent ones take their defaults.
        validated : bool, default False
            The ranges were already checked (by the estimator's ``_validate_params``).

        Raises
        ------
        InputError
            A value out of its `PARAMETER_RULES` range (a ``ValueError``), or a combination
            of options that has no meaning.
        TypeError
            An unknown parameter name.

        Examples
        --------
        >>> Options.from_params({"sigma_coef": 1.5}).sigma_coef
        1.5
        """
        if not validated:
            check_parameters(params)
        options = cls(**params)
        options.check()
        return options

    def params(self) -> dict[str, Any]:
        """Return the options as constructor keywords of `RBFSetClassifier`.

        Examples
        --------
        >>> Options().params()["combine"]
        'and'
        """
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def check(self) -> None:
        """Raise for option combinations that have no meaning.

        Examples
        --------
        >>> try:
        ...     Options(relative_margin="auto").check()
        ... except ValueError as err:
        ...     print(str(err)[:40])
        relative_margin='auto' calibrates the ma
        """
        if self.relative_margin == "auto" and self.coverage is None:
            raise InputError(
                "relative_margin='auto' calibrates the margin on the coverage calibration "
                "scores: it needs coverage=<float>; got coverage=None (or pass a float margin)"
            )
        weighted = self.group_weights is not None
        if weighted and (self.coverage is None or self.combine not in DISTANCE_COMBINES):
            raise InputError(
                "group_weights='calibrated' weighs the group distances by their calibration "
                "spread: it needs coverage=<float> and combine='sum-distance' or "
                f"'sum-centre-distance'; got coverage={self.coverage!r}, "
                f"combine={self.combine!r}"
            )
        if self.novelty is not None and self.coverage is None:
            raise InputError(
                f"novelty={self.novelty!r} calibrates its threshold on the cross-fitted "
                "calibration objects: it needs coverage=<float>; got coverage=None"
            )
        self._check_group_scale()
        if self.novelty_scale is not None and self.novelty != "nearest-exemplar":
            raise InputError(
                f"novelty_scale={self.novelty_scale!r} divides each class's nearest-exemplar "
                "distance by its calibration scale: it needs novelty='nearest-exemplar'; got "
                f"novelty={self.novelty!r}"
            )
        if self.novelty_metric != "sum" and (
            self.novelty != "nearest-exemplar" or self.novelty_scale is not None
        ):
            raise InputError(
                f"novelty_metric={self.novelty_metric!r} measures the nearest-exemplar "
                "novelty: it needs novelty='nearest-exemplar' and novelty_scale=None; got "
                f"novelty={self.novelty!r}, novelty_scale={self.novelty_scale!r}"
            )
        self._check_exemplar_options()

    def _check_group_scale(self) -> None:
        """Raise unless ``group_scale`` is None or positive weights on the global scaling."""
        if self.group_scale is None:
            return
        if self.scaling != "standard":
            raise InputError(
                "group_scale weighs the globally standardised columns of each group: it needs "
                f"scaling='standard'; got scaling={self.scaling!r}"
            )
        for name, weight in self.group_scale.items():
            ok = isinstance(weight, Real) and not isinstance(weight, bool)
            if not isinstance(name, str) or not ok or not 0 < float(weight) < math.inf:
                raise InputError(
                    f"group_scale must map group names to weights > 0; got {name!r}: {weight!r}"
                )

    def _check_exemplar_options(self) -> None:
        """Raise for options that read exemplars without keeping any, or mix their units."""
        users = {
            "membership": self.membership != "nodes",
            "novelty": self.novelty == "nearest-exemplar",
            "cascade": bool(self.cascade),
        }
        needing = [name for name, used in users.items() if used]
        if needing and self.exemplars is None:
            raise InputError(
                f"{needing} read the classes' exemplars, but exemplars=None keeps none: "
                "pass exemplars=<max per class> (e.g. 256)"
            )
        mixed = self.combine != "sum-centre-distance" or self.scaling == "class"
        if self.membership != "nodes" and (mixed or self.group_weights is not None):
            raise InputError(
                f"membership={self.membership!r} compares exemplar distances with node "
                "distances in model space: it needs combine='sum-centre-distance', "
                "group_weights=None and scaling other than 'class'; got "
                f"combine={self.combine!r}, group_weights={self.group_weights!r}, "
                f"scaling={self.scaling!r}"
            )

    def coupled(self) -> list[str]:
        """Name the options that make classes depend on each other when training.

        With none of them, each class trains alone and a merge of classes trained apart
        is the serial model exactly.

        Examples
        --------
        >>> Options(sigma_coef=1.0).coupled(), Options(coverage=0.9).coupled()
        ([], ['coverage'])
        """
        coupled = {
            "shuffle": self.shuffle is not False,
            "coverage": self.coverage is not None,
            "scaling": self.scaling == "standard",
            "novelty": self.novelty is not None,
            # the log columns of these are fitted on the first fit's samples of every class
            "shape_transform": self.shape_transform in ("log-positive", "log-skew"),
        }
        return [k for k, v in coupled.items() if v]

    def check_independent(self, caller: str) -> None:
        """Raise unless every class can be trained alone (`coupled` is empty).

        Examples
        --------
        >>> Options().check_independent("fit_parallel")
        """
        names = self.coupled()
        if names:
            raise InputError(
                f"{caller} trains each class alone, but {names} couple the classes "
                f"({_COUPLING_REASONS}): use RBFSetClassifier(...).fit for these"
            )

    @property
    def is_output_test(self) -> bool:
        """Whether sets come from 'output >= 0.5' (the paper's uncalibrated test).

        Examples
        --------
        >>> Options().is_output_test, Options(coverage=0.9).is_output_test
        (True, False)
        """
        return self.coverage is None and self.combine in OUTPUT_COMBINES

    def network(self, sigma: float, rng: np.random.RandomState) -> GaussianRBFNetwork:
        """Return an untrained network of width ``sigma`` with these training options.

        With ``shuffle`` its seed is drawn from ``rng`` (one draw per network, in the order
        the networks are made), so that a refit from the same ``random_state`` repeats.

        Examples
        --------
        >>> Options(epochs=2).network(0.5, np.random.RandomState(0)).epochs
        2
        """
        seed = int(rng.randint(np.iinfo(np.int32).max)) if self.shuffle else None
        return GaussianRBFNetwork(
            sigma,
            normalized=self.normalized,
            tolerance=self.tolerance,
            epochs=self.epochs,
            learning_rate=self.learning_rate,
            threshold=self.threshold,
            centre_mix=self.centre_mix,
            shuffle=self.shuffle,
            random_state=seed,
        )
