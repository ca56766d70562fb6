"""The scikit-learn estimator of the paper's classifier (§V-B): label sets from RBF networks.

Examples
--------
>>> from rgbd_rbf.classify import RBFSetClassifier
>>> clf = RBFSetClassifier().fit([[0.0], [0.1], [5.0], [5.1]], ["cup", "cup", "box", "box"])
>>> clf.predict([[5.05]]).tolist()
['box']
"""

from ._estimator import RBFSetClassifier
from ._groups import SIGNATURE_GROUPS
from ._presets import PRESETS

__all__ = ["PRESETS", "SIGNATURE_GROUPS", "RBFSetClassifier"]
