"""The scikit-learn estimator of the paper's classifier (§V-B): label sets from RBF networks.

`RBFSetClassifier` is the estimator; what it learns is a `ClassifierState` (its
``state_``), one `ClassModel` per class, built with checked `Options`.

Notes
-----
**Calibrated coverage.** With ``coverage`` set, ``fit(X, y, groups)`` cross-fits each
class on its own: its calibration groups (videos, scenes, physical objects, blocks of
frames; ``groups=None``: contiguous blocks in the order given) are cut into
``calibration_folds`` folds; each fold is scored by networks trained on the class's
other folds; the final networks are trained on all the class's samples. If the ``n``
scores and a new object's score are exchangeable, the ``ceil((n + 1) coverage)``-th
smallest score is a threshold with ``P(true label kept) >= coverage`` (split
conformal). Limits, stated plainly: cross-fitting then refitting on all data is the
cross-conformal setting, whose guarantee is weaker (down to ``1 - 2 (1 - coverage)``
in the worst case); the pooled mode assumes the classes' normalised scores are
exchangeable; and objects seen from a viewpoint absent from training are *not*
exchangeable with the calibration groups, so the achieved coverage must be measured
(``benchmarks/ablation.py``).

**Relative rule.** With ``relative_margin`` a label within its class's threshold is
still dropped when another class fits far better (``r_c > margin × min_k r_k``). The
networks, thresholds and `nonconformity` of every class still depend on its own samples
only (adding a class leaves them bit-identical), but the *set* does not: a new class
that fits an object much better removes the others' labels from its set. ``"auto"``
takes, for each cross-fitted calibration sample of class ``c``, ``r_c`` from the networks
of ``c`` that did not see it and ``r_k`` of every other class from its final networks
(trained on their own samples only, which never contain it), and sets the margin to the
``ceil((n + 1) · 0.99)``-th smallest ratio ``r_c / min_k r_k``: by the union bound the
true label is then lost with probability at most ``1 - coverage + 0.01`` under the same
exchangeability assumption (and the same caveats) as the thresholds.

Examples
--------
>>> from rgbd_rbf.classify import RBFSetClassifier
>>> clf = RBFSetClassifier().fit([[0.0], [0.1], [5.0], [5.1]], ["cup", "cup", "box", "box"])
>>> clf.predict([[5.05]]).tolist()
['box']
"""

from typing import TYPE_CHECKING, Any

from ._class_model import CLASS_VALUES, ClassModel, ClassValue, StateError
from ._cues import FORM_CUE_NAMES, append_form_cues
from ._groups import SIGNATURE_GROUPS
from ._layout import StateLayout
from ._params import Options
from ._predictor import SetPredictor, predictor_of
from ._presets import PRESETS
from ._state import ClassifierState
from ._transform import skew_reducing_columns

if TYPE_CHECKING:
    from ._estimator import RBFSetClassifier

__all__ = [
    "CLASS_VALUES",
    "FORM_CUE_NAMES",
    "PRESETS",
    "SIGNATURE_GROUPS",
    "ClassModel",
    "ClassValue",
    "ClassifierState",
    "Options",
    "RBFSetClassifier",
    "SetPredictor",
    "StateError",
    "StateLayout",
    "append_form_cues",
    "predictor_of",
    "skew_reducing_columns",
]


def __getattr__(name: str) -> Any:
    # the estimator is imported when first named: it needs scikit-learn (seconds to import),
    # which predicting from a saved model (`SetPredictor`) does not
    if name == "RBFSetClassifier":
        from ._estimator import RBFSetClassifier

        return RBFSetClassifier
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
