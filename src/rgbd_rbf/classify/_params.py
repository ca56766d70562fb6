"""The parameters of `RBFSetClassifier` and every rule about them, in one place.

`PARAMETER_CONSTRAINTS` is scikit-learn's declaration of each parameter's range;
`Options` is a validated, read-only copy of the parameters that also answers the questions
the rest of the package asks about them (which combinations mean nothing, which options
couple the classes, how a network is built).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from numbers import Integral, Real
from typing import Any

import numpy as np
from sklearn.utils._param_validation import Interval, StrOptions, validate_parameter_constraints

from ..errors import InputError
from ..rbf import SIGMA_RULES, GaussianRBFNetwork
from ._scores import COMBINES, DISTANCE_COMBINES, OUTPUT_COMBINES

__all__ = ["PARAMETER_CONSTRAINTS", "Options"]

PARAMETER_CONSTRAINTS: dict[str, list[Any]] = {
    "sigma_coef": [Interval(Real, 0, None, closed="neither")],
    "groups": [StrOptions({"auto"}), list, tuple, dict],
    "tolerance": [Interval(Real, 0, None, closed="left")],
    "epochs": [Interval(Integral, 1, None, closed="left")],
    "learning_rate": [Interval(Real, 0, None, closed="left")],
    "threshold": [Interval(Real, 0, None, closed="left")],
    "centre_mix": [Interval(Real, 0, 1, closed="both")],
    "normalized": ["boolean"],
    "sigma_single": [None, Interval(Real, 0, None, closed="neither")],
    "shuffle": ["boolean"],
    "random_state": ["random_state"],
    "outlier_label": [None, Real, str],
    "shape_transform": [None, StrOptions({"log"})],
    "scaling": [None, StrOptions({"standard", "class"})],
    "sigma_rule": [StrOptions(set(SIGMA_RULES))],
    "combine": [StrOptions(set(COMBINES))],
    "coverage": [None, Interval(Real, 0, 1, closed="neither")],
    "calibration": [StrOptions({"pooled", "class", "global"})],
    "calibration_folds": [Interval(Integral, 2, None, closed="left")],
    "group_weights": [None, StrOptions({"calibrated"})],
    "relative_margin": [None, Interval(Real, 1, None, closed="left"), StrOptions({"auto"})],
    "novelty": [None, StrOptions({"nearest-node"})],
    "novelty_coverage": [Interval(Real, 0, 1, closed="neither")],
}

# Why each coupling option makes a class's result depend on the others (see `coupled`).
_COUPLING_REASONS = (
    "shuffle draws one seed sequence for all networks; coverage pools every class's "
    "calibration scores; scaling='standard' uses all samples; novelty pools every class's "
    "nodes"
)


@dataclass(frozen=True, eq=False)
class Options:
    """The parameters of one `RBFSetClassifier`, checked (see its docstring for each).

    Build it with `from_params`, which applies `PARAMETER_CONSTRAINTS` and `check`; the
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
    sigma_rule: str = "max-nn"
    combine: str = "and"
    coverage: float | None = None
    calibration: str = "pooled"
    calibration_folds: int = 5
    group_weights: str | None = None
    relative_margin: float | str | None = None
    novelty: str | None = None
    novelty_coverage: float = 0.95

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
        sklearn.utils._param_validation.InvalidParameterError
            A value out of its range (a ``ValueError``), with scikit-learn's message.
        TypeError
            An unknown parameter name.
        InputError
            A combination of options that has no meaning.

        Examples
        --------
        >>> Options.from_params({"sigma_coef": 1.5}).sigma_coef
        1.5
        """
        if not validated:
            validate_parameter_constraints(
                PARAMETER_CONSTRAINTS, dict(params), caller_name="RBFSetClassifier"
            )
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
