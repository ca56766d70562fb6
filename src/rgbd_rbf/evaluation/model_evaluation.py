"""``rgbd_rbf.evaluate``: a trained model on a manifest's split — the job of ``rgbd-rbf evaluate``.

The split's signatures are computed with the model's own settings (a different signature is
refused, not silently applied), and the model's label sets are measured: one view per object
(`set_metrics`), or the sets of ``fuse_views`` views of one object fused (`evaluate_fused`).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from rgbd_rbf.errors import InputError

if TYPE_CHECKING:
    from rgbd_rbf.datasets import FeatureSettings, Manifest
    from rgbd_rbf.evaluation.metrics import SetReport
    from rgbd_rbf.models import TrainedModel

__all__ = ["Evaluation", "evaluate", "report_text"]


@dataclass(frozen=True)
class Evaluation:
    """What `evaluate` measured, with the parameters of the run.

    Attributes
    ----------
    parameters : dict
        ``model`` (its file), ``manifest``, ``split``, ``features`` (the signature
        settings), ``classes`` and the model's parameters.
    report : SetReport or None
        One view per object (``fuse_views=1``).
    fused : dict or None
        The `evaluate_fused` document (``fuse_views > 1``).
    problems : tuple of RowProblem
        The manifest rows skipped (bad rows).

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.evaluation import set_metrics
    >>> report = set_metrics(np.array([[True, False]]), ["cup"], ["cup", "box"])
    >>> Evaluation({"split": "test"}, report).to_dict()["parameters"]
    {'split': 'test'}
    """

    parameters: dict[str, Any]
    report: SetReport | None = None
    fused: dict[str, Any] | None = None
    problems: tuple[Any, ...] = field(default=(), repr=False)

    def to_dict(self) -> dict[str, Any]:
        """Return the JSON document of ``rgbd-rbf evaluate --json``.

        Examples
        --------
        >>> import numpy as np
        >>> from rgbd_rbf.evaluation import set_metrics
        >>> report = set_metrics(np.array([[True, False]]), ["cup"], ["cup", "box"])
        >>> result = Evaluation({"split": "test"}, report)
        >>> sorted(result.to_dict())
        ['overall', 'parameters', 'per_class', 'unknown']
        """
        if self.fused is not None:
            return {**self.fused, "parameters": {**self.parameters, **self.fused["parameters"]}}
        assert self.report is not None  # one of the two is always set by `evaluate`
        return {**self.report.to_dict(), "parameters": self.parameters}

    def to_json(self) -> str:
        """Return `to_dict` as one line of JSON.

        Examples
        --------
        >>> import numpy as np
        >>> from rgbd_rbf.evaluation import set_metrics
        >>> report = set_metrics(np.array([[True, False]]), ["cup"], ["cup", "box"])
        >>> result = Evaluation({"split": "test"}, report)
        >>> result.to_json()[:12]
        '{"overall": '
        """
        return json.dumps(self.to_dict())

    def to_text(self) -> str:
        """Return the table ``rgbd-rbf evaluate`` prints (per class, overall, unknown).

        Examples
        --------
        >>> import numpy as np
        >>> from rgbd_rbf.evaluation import set_metrics
        >>> report = set_metrics(np.array([[True, False]]), ["cup"], ["cup", "box"])
        >>> result = Evaluation({"split": "test"}, report)
        >>> result.to_text().splitlines()[-1].split()[:3]
        ['OVERALL', '1', '1']
        """
        if self.fused is not None:
            return _fused_text(self.to_dict())
        assert self.report is not None
        return report_text(self.report)


def evaluate(
    model: TrainedModel | str | os.PathLike[str],
    manifest: Manifest | str | os.PathLike[str],
    *,
    split: str | None = "test",
    fuse_views: int = 1,
    rule: str = "intersection",
    fallback: str = "union",
    settings: FeatureSettings | None = None,
    cache: Any = True,
    progress: bool = False,
    strict: bool = False,
) -> Evaluation:
    """Measure a trained model's label sets on a manifest's split.

    Parameters
    ----------
    model : TrainedModel or path-like
        A trained model, or its file (`TrainedModel.load`).
    manifest : Manifest or path-like
    split : str or None, default "test"
    fuse_views : int, default 1
        Fuse the sets of this many views of one object (1: no fusion).
    rule, fallback : str
        The fusion rule and the intersection's fallback (`evaluate_fused`).
    settings : FeatureSettings, optional
        Must be the model's own when given (``--paper-features`` on the command line): a
        model is measured on the signature it was trained on, never another.
    cache, progress, strict
        As `rgbd_rbf.datasets.compute_features`.

    Returns
    -------
    Evaluation

    Raises
    ------
    InputError
        ``fuse_views < 1``, settings that are not the model's, an empty split.

    Examples
    --------
    >>> from rgbd_rbf import evaluate, train
    >>> from rgbd_rbf.datasets import sample_path
    >>> manifest = sample_path() / "manifest.csv"
    >>> result = evaluate(train(manifest, cache=False), manifest, cache=False)
    >>> result.report.overall.n, result.parameters["split"]
    (26, 'test')
    """
    from rgbd_rbf.datasets.cache import split_features
    from rgbd_rbf.evaluation.fusion import evaluate_fused
    from rgbd_rbf.evaluation.metrics import set_metrics
    from rgbd_rbf.models import TrainedModel

    if fuse_views < 1:
        raise InputError(f"--fuse-views must be >= 1; got {fuse_views}")
    trained = model if isinstance(model, TrainedModel) else TrainedModel.load(model)
    trained.require_settings(settings)
    options = {"cache": cache, "progress": progress, "strict": strict}
    table = split_features(manifest, split, settings=trained.settings, **options)
    parameters = {
        "model": trained.path,
        "manifest": str(getattr(manifest, "path", manifest)),
        "split": split,
        "features": trained.settings.entry(),
        **_model_parameters(trained.estimator),
    }
    problems = tuple(table.report.problems)
    if fuse_views > 1:
        fused = evaluate_fused(
            trained, table.X, table.y, table.objects, fuse_views, rule=rule, fallback=fallback
        )
        return Evaluation(parameters, fused=fused, problems=problems)
    report = set_metrics(trained.predict_set(table.X), table.y, trained.classes_)
    return Evaluation(parameters, report=report, problems=problems)


def _model_parameters(estimator: Any) -> dict[str, Any]:
    """Classes and JSON-able parameters of a fitted estimator, for reports."""
    params = {k: v for k, v in estimator.get_params().items() if _jsonable(v)}
    return {"classes": [str(c) for c in estimator.classes_], **params}


def _jsonable(value: Any) -> bool:
    try:
        json.dumps(value)
    except TypeError:
        return False
    return True


def report_text(report: SetReport) -> str:
    """Return a set-metrics report as the table people read (per class, overall, unknown).

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.evaluation import set_metrics
    >>> sets = np.array([[True, False], [True, True]])
    >>> print(report_text(set_metrics(sets, ["cup", "box"], ["cup", "box"])))
    class                n  correct  multi  empty  wrong   cov %  labels
    cup                  1        1      0      0      0   100.0    1.00
    box                  1        1      1      0      0   100.0    2.00
    OVERALL              2        2      1      0      0   100.0    1.50
    """

    def pct(v: float | None) -> str:
        return "-" if v is None else f"{100 * v:.1f}"

    lines = [
        f"{'class':<16}{'n':>6}{'correct':>9}{'multi':>7}{'empty':>7}{'wrong':>7}{'cov %':>8}"
        f"{'labels':>8}"
    ]
    for name, m in [*report.per_class.items(), ("OVERALL", report.overall)]:
        ml = "-" if m.mean_labels is None else f"{m.mean_labels:.2f}"
        lines.append(
            f"{name:<16}{m.n:>6}{m.correct:>9}{m.multi_labelled:>7}{m.empty:>7}{m.wrong:>7}"
            f"{pct(m.coverage):>8}{ml:>8}"
        )
    u = report.unknown
    if u.n:
        lines.append(
            f"unknown labels: {u.n} objects, {u.empty} rejected (empty set), "
            f"{u.n - u.empty} accepted, {u.mean_labels:.2f} labels on average"
        )
    return "\n".join(lines)


def _fused_text(fused: dict[str, Any]) -> str:
    """Short human-readable summary of a fused evaluation."""
    o, p = fused["overall"], fused["parameters"]
    lines = [
        f"{p['n_groups']} groups of {p['fuse_views']} views ({p['rule']}): coverage "
        f"{100 * (o['coverage'] or 0):.1f} %, {o['mean_labels'] or 0:.2f} labels, "
        f"{o['singleton_correct']} singleton-correct of {o['n']}"
    ]
    for name, m in fused["per_class"].items():
        lines.append(f"  {name:<14} n={m['n']:<4} coverage {100 * (m['coverage'] or 0):5.1f} %")
    return "\n".join(lines)
