"""A trained model: the estimator, the signature it was trained on, and what its file records.

`TrainedModel` is what `rgbd_rbf.train` returns and what every command applies: the
estimator (an `~rgbd_rbf.classify.RBFSetClassifier`, or the predict-only
`~rgbd_rbf.classify.SetPredictor`), the `~rgbd_rbf.datasets.FeatureSettings` of the signatures
it was trained on, and the rest of its file's metadata (the preset, the manifest). A model is
only ever applied to its own kind of signature: `signature` computes it, `recognize` and the
command line read the settings from here, and a file that records none is refused by `load`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rgbd_rbf.errors import InputError, ModelFileError

if TYPE_CHECKING:
    from rgbd_rbf.classify import SetPredictor
    from rgbd_rbf.datasets.table import FeatureSettings

__all__ = ["TrainedModel", "TrainingRun", "model_settings"]


@dataclass(frozen=True)
class TrainingRun:
    """What one `rgbd_rbf.train` call did (reported, not saved in the model file).

    Attributes
    ----------
    n_objects : int
        The objects trained on.
    preset : str or None
        The preset fitted (None when classes were added to a saved model).
    kept : tuple of str
        With ``add``: the saved model's classes, unchanged.
    problems : tuple of RowProblem
        The manifest rows skipped (bad rows).

    Examples
    --------
    >>> TrainingRun(41, "robust").summary(), TrainingRun(5, None, ("ball", "bowl")).summary()
    ('41 objects, preset robust', 'classes ball, bowl kept unchanged')
    """

    n_objects: int
    preset: str | None
    kept: tuple[str, ...] = ()
    problems: tuple[Any, ...] = field(default=(), repr=False)

    def summary(self) -> str:
        """Return the run in a few words, as ``rgbd-rbf train`` prints it.

        Examples
        --------
        >>> TrainingRun(12, "paper").summary()
        '12 objects, preset paper'
        """
        if self.preset is None:
            return f"classes {', '.join(self.kept)} kept unchanged"
        return f"{self.n_objects} objects, preset {self.preset}"


@dataclass(frozen=True, eq=False)
class TrainedModel:
    """A fitted estimator with the signature settings it was trained on.

    Attributes
    ----------
    estimator : RBFSetClassifier or SetPredictor
        Fitted; `SetPredictor` when loaded with ``predict_only=True``.
    settings : FeatureSettings
        How its signatures are computed (cleaning, units, colour form).
    metadata : mapping
        The rest of what its file records beside the settings: ``preset``, ``manifest``, …
    path : str or None
        The file it was read from, as given (None for a model not read from a file).
    run : TrainingRun or None
        What the `rgbd_rbf.train` call that made it did (None for a model read from a file).

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf import RBFSetClassifier
    >>> from rgbd_rbf.datasets import DEFAULT_SETTINGS
    >>> X = np.array([[0.0], [0.1], [5.0], [5.1]])
    >>> clf = RBFSetClassifier().fit(X, ["box", "box", "cup", "cup"])
    >>> model = TrainedModel(clf, DEFAULT_SETTINGS, {"preset": "paper"})
    >>> model.classes_.tolist(), model.predict_set(np.array([[5.05]])).tolist()
    (['box', 'cup'], [[False, True]])
    """

    estimator: Any
    settings: FeatureSettings
    metadata: Mapping[str, Any] = field(default_factory=dict)
    path: str | None = None
    run: TrainingRun | None = None

    @property
    def classes_(self) -> np.ndarray:
        """``(K,)`` the class labels, in the order of every set's columns."""
        classes: np.ndarray = self.estimator.classes_
        return classes

    @property
    def signature_options(self) -> dict[str, Any]:
        """``units`` and ``colour`` of `rgbd_rbf.features.compute_signature` for this model.

        And ``surface=True`` when its signatures end with the five surface cues (the
        recognizer then computes them for every region it classifies).

        Examples
        --------
        >>> from rgbd_rbf.datasets import PAPER_SETTINGS
        >>> TrainedModel(None, PAPER_SETTINGS).signature_options
        {'units': 'paper', 'colour': 'degrees'}
        """
        options: dict[str, Any] = {"units": self.settings.units, "colour": self.settings.colour}
        if self.settings.surface:
            options["surface"] = True
        return options

    def set_predictor(self) -> SetPredictor | None:
        """Return the `SetPredictor` that answers for the estimator, or None for another kind.

        `rgbd_rbf.classify.predictor_of` of the estimator: the recognizer scores a frame's
        signatures through it, without scikit-learn's input validation.

        Examples
        --------
        >>> import numpy as np
        >>> from rgbd_rbf import RBFSetClassifier
        >>> from rgbd_rbf.datasets import DEFAULT_SETTINGS
        >>> X = np.array([[0.0], [0.1], [5.0], [5.1]])
        >>> model = TrainedModel(RBFSetClassifier().fit(X, ["a", "a", "b", "b"]), DEFAULT_SETTINGS)
        >>> bool((model.set_predictor().decision_function(X) == model.decision_function(X)).all())
        True
        """
        from rgbd_rbf.classify import predictor_of

        return predictor_of(self.estimator)

    def predict_set(self, X: Any) -> np.ndarray:
        """``(n, K)`` bool label sets of signatures ``X (n, 12)``, columns in `classes_` order.

        Examples
        --------
        >>> import numpy as np
        >>> from rgbd_rbf import RBFSetClassifier
        >>> from rgbd_rbf.datasets import DEFAULT_SETTINGS
        >>> X = np.array([[0.0], [0.1], [5.0], [5.1]])
        >>> model = TrainedModel(RBFSetClassifier().fit(X, ["a", "a", "b", "b"]), DEFAULT_SETTINGS)
        >>> model.predict_set(np.array([[0.05], [9.0]])).tolist()
        [[True, False], [False, False]]
        """
        sets: np.ndarray = self.estimator.predict_set(X)
        return sets

    def decision_function(self, X: Any) -> np.ndarray:
        """``(n, K)`` the raw network outputs (``>= 0.5`` is in the set).

        Examples
        --------
        >>> import numpy as np
        >>> from rgbd_rbf import RBFSetClassifier
        >>> from rgbd_rbf.datasets import DEFAULT_SETTINGS
        >>> X = np.array([[0.0], [0.1], [5.0], [5.1]])
        >>> model = TrainedModel(RBFSetClassifier().fit(X, ["a", "a", "b", "b"]), DEFAULT_SETTINGS)
        >>> bool((model.decision_function(X) >= 0.5).any(axis=1).all())
        True
        """
        scores: np.ndarray = self.estimator.decision_function(X)
        return scores

    def predict(self, X: Any) -> np.ndarray:
        """``(n,)`` one label per signature (the estimator's rule, rejection opt-in).

        Examples
        --------
        >>> import numpy as np
        >>> from rgbd_rbf import RBFSetClassifier
        >>> from rgbd_rbf.datasets import DEFAULT_SETTINGS
        >>> X = np.array([[0.0], [0.1], [5.0], [5.1]])
        >>> model = TrainedModel(RBFSetClassifier().fit(X, ["a", "a", "b", "b"]), DEFAULT_SETTINGS)
        >>> model.predict(np.array([[5.05]])).tolist()
        ['b']
        """
        labels: np.ndarray = self.estimator.predict(X)
        return labels

    def signature(self, points: np.ndarray, colors: np.ndarray) -> np.ndarray:
        """``(12,)`` the signature of one object's points ``(N, 3)`` and colours ``(N, 3)``.

        Computed as the model's training signatures were (`signature_options`): ``(17,)``,
        the five surface cues of the points appended, for a model trained with them.

        Examples
        --------
        >>> import numpy as np
        >>> from rgbd_rbf.datasets import PAPER_SETTINGS
        >>> model = TrainedModel(None, PAPER_SETTINGS)
        >>> points = np.array([[0.0, 0.0, 1.0], [0.1, 0.0, 1.0]])
        >>> float(model.signature(points, np.zeros((2, 3), np.uint8))[0])  # millimetres
        100.0
        """
        from rgbd_rbf.features import compute_signature

        s = self.settings
        signature = compute_signature(points, colors, units=s.units, colour=s.colour)
        if not s.surface:
            return signature
        from rgbd_rbf.features.surface import region_surface_cues

        return np.concatenate([signature, region_surface_cues(points)])

    def require_settings(self, settings: FeatureSettings | None) -> None:
        """Refuse signature settings that are not the model's own (None passes).

        A model answers only about the signature it was trained on: asked about another
        (``--paper-features`` on a model of SI signatures), it would answer wrongly and
        silently, so the request is an error instead.

        Examples
        --------
        >>> from rgbd_rbf.datasets import DEFAULT_SETTINGS, PAPER_SETTINGS
        >>> model = TrainedModel(None, DEFAULT_SETTINGS, path="m.npz")
        >>> model.require_settings(PAPER_SETTINGS)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rgbd_rbf.errors.InputError: m.npz: the model was trained on signatures clean=True, ...
        """
        if settings is None or settings == self.settings:
            return
        raise InputError(
            f"{self.path or 'the model'}: the model was trained on signatures "
            f"{_describe(self.settings)}, not {_describe(settings)} (--paper-features); "
            "it is applied to its own signature only"
        )

    def save(self, path: str | PathLike[str]) -> Path:
        """Write the model, its settings and metadata to one ``.npz`` file (atomic, no pickle).

        Examples
        --------
        >>> import numpy as np, tempfile, pathlib
        >>> from rgbd_rbf import RBFSetClassifier
        >>> from rgbd_rbf.datasets import DEFAULT_SETTINGS
        >>> clf = RBFSetClassifier().fit(np.array([[0.0], [5.0]]), ["box", "cup"])
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     path = TrainedModel(clf, DEFAULT_SETTINGS).save(pathlib.Path(tmp) / "m.npz")
        ...     TrainedModel.load(path).settings == DEFAULT_SETTINGS
        True
        """
        from rgbd_rbf.models.persistence import save_model

        metadata = dict(self.metadata)
        return save_model(self.estimator, path, settings=self.settings, metadata=metadata)

    @classmethod
    def load(
        cls,
        path: str | PathLike[str],
        *,
        predict_only: bool = False,
        settings: FeatureSettings | None = None,
    ) -> TrainedModel:
        """Read a model file with the signature settings it records.

        Parameters
        ----------
        path : str or path-like
        predict_only : bool, default False
            Read the estimator as a `SetPredictor` (same answers, without importing
            scikit-learn: what the prediction commands use).
        settings : FeatureSettings, optional
            The signature the caller means to apply the model to: refused unless it is the
            model's own (`require_settings`).

        Raises
        ------
        ModelFileError
            The file is damaged (as `rgbd_rbf.load_model`), or it records no signature
            settings, or settings that are not this version's.
        InputError
            ``settings`` that are not the model's.

        Examples
        --------
        >>> import numpy as np, tempfile, pathlib
        >>> from rgbd_rbf import RBFSetClassifier, save_model
        >>> clf = RBFSetClassifier().fit(np.array([[0.0], [5.0]]), ["box", "cup"])
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     bare = save_model(clf, pathlib.Path(tmp) / "bare.npz")
        ...     TrainedModel.load(bare)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rgbd_rbf.errors.ModelFileError: ...bare.npz: the file records no signature settings...
        """
        from rgbd_rbf.models import persistence

        read = (
            persistence.load_predictor_and_metadata
            if predict_only
            else persistence.load_model_and_metadata
        )
        estimator, metadata = read(path)
        if "features" not in metadata:
            raise ModelFileError(
                path,
                "the file records no signature settings (it was saved by save_model without "
                "settings=), so the signature it expects is unknown; save it with "
                "save_model(model, path, settings=...) or train it with 'rgbd-rbf train'",
            )
        model = cls(estimator, model_settings(metadata.pop("features"), path), metadata, str(path))
        model.require_settings(settings)
        return model


def model_settings(features: Any, path: str | PathLike[str]) -> FeatureSettings:
    """Return a model file's recorded signature settings, or raise `ModelFileError` naming it.

    Examples
    --------
    >>> model_settings({"clean": False, "units": "paper", "colour": "degrees"}, "m.npz")
    FeatureSettings(clean=False, units='paper', colour='degrees', surface=False)
    >>> model_settings("si", "m.npz")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    rgbd_rbf.errors.ModelFileError: m.npz: its metadata 'features' entry 'si' is not a JSON...
    """
    from rgbd_rbf.datasets.table import FeatureSettings

    problem = None
    if not isinstance(features, dict):
        problem = f"is not a JSON object of signature settings (got {type(features).__name__})"
    else:
        try:
            return FeatureSettings(**features)
        except TypeError as err:  # an entry FeatureSettings does not have
            problem = f"holds an unknown setting ({err})"
        except InputError as err:  # a value out of range
            problem = f"holds a bad value ({err})"
    raise ModelFileError(
        path,
        f"its metadata 'features' entry {features!r} {problem}; the settings are "
        "clean/units/colour/surface (retrain the model with this version of rgbd-rbf)",
    )


def _describe(settings: FeatureSettings) -> str:
    """``clean=True, units='si', colour='cartesian'``: settings as a user reads them."""
    text = f"clean={settings.clean}, units={settings.units!r}, colour={settings.colour!r}"
    return text + (", with the surface cues" if settings.surface else "")
