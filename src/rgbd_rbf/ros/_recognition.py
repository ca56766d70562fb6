"""The live node's recognition, without ROS: a model, its recognizer and tracker, one step.

`LiveRecognition` is what a parameter change swaps as a whole (a new model, another
segmentation mode or region size, another fixed frame): the node keeps a reference to one and
replaces it, so that a frame in progress finishes with the settings it started with.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from rgbd_rbf.errors import InputError, ModelFileError
from rgbd_rbf.io import Frame
from rgbd_rbf.recognition.pipeline import BACKGROUND_MODES, MODES, FrameRecognizer
from rgbd_rbf.recognition.tracking import FUSION_RULES, FrameHeader, Tracker, WatchedFrame, follow
from rgbd_rbf.ros.messages import frame_messages

__all__ = ["LiveRecognition", "RecognitionSettings", "load_model"]


def load_model(path: str) -> tuple[Any, dict[str, str]]:
    """Return a model file's predictor and its signature options (units, colour, surface).

    Raises
    ------
    ModelFileError
        A damaged model file, or a signature entry this version does not know.
    FileNotFoundError
        No file at ``path``.

    Examples
    --------
    >>> load_model("")
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: parameter 'model' is empty: give the path of a model file ...
    """
    if not path:
        raise InputError(
            "parameter 'model' is empty: give the path of a model file (--model M, or "
            "--ros-args -p model:=M)"
        )
    from rgbd_rbf.datasets.table import FeatureSettings
    from rgbd_rbf.models.persistence import load_predictor_and_metadata

    model, metadata = load_predictor_and_metadata(path)
    features = metadata.get("features", {})
    try:
        settings = FeatureSettings(**features) if isinstance(features, dict) else None
    except (TypeError, InputError) as err:
        raise ModelFileError(path, f"its signature settings {features!r}: {err}") from err
    if settings is None:
        raise ModelFileError(path, f"its signature settings {features!r} are not an object")
    options: dict[str, Any] = {"units": settings.units, "colour": settings.colour}
    if settings.surface:
        options["surface"] = True
    return model, options


@dataclass(frozen=True)
class RecognitionSettings:
    """The node parameters that shape recognition (a change swaps a new `LiveRecognition`).

    Attributes
    ----------
    model : str
        Path of the model file.
    mode : {"convexity", "depth-gap"}
        Segmentation (as ``--mode``).
    min_size : int
        Smallest region kept, pixels; 0 = the segmentation's default.
    background : {"", "mark", "drop", "keep"}
        Background regions (as ``--background``; "" = the mode's default, ``"mark"`` in the
        convexity mode, ``"keep"`` in the depth-gap mode); a marked region is not followed.
    fixed_frame : str
        ``/tf`` frame to track objects in; "" = the camera frame.
    gate : float
        Largest move of an object between frames, metres.
    max_missed : int
        Frames an object may go unseen before its track closes.
    fusion_rule : str
        Set fusion over a track's views (`rgbd_rbf.recognition.tracking.FUSION_RULES`).
    """

    model: str
    mode: str = "convexity"
    min_size: int = 0
    background: str = ""
    fixed_frame: str = ""
    gate: float = 0.1
    max_missed: int = 30
    fusion_rule: str = "intersection"

    def check(self) -> None:
        """Raise `InputError` naming the parameter that is out of range."""
        if self.mode not in MODES:
            raise InputError(f"parameter 'mode' must be one of {list(MODES)}; got {self.mode!r}")
        if self.background and self.background not in BACKGROUND_MODES:
            raise InputError(
                f"parameter 'background' must be one of {list(BACKGROUND_MODES)}; "
                f"got {self.background!r}"
            )
        if self.min_size < 0:
            raise InputError(f"parameter 'min_size' must be ≥ 0; got {self.min_size}")
        if not (np.isfinite(self.gate) and self.gate > 0):
            raise InputError(f"parameter 'gate' must be > 0 metres; got {self.gate}")
        if self.max_missed < 0:
            raise InputError(f"parameter 'max_missed' must be ≥ 0; got {self.max_missed}")
        if self.fusion_rule not in FUSION_RULES:
            raise InputError(
                f"parameter 'fusion_rule' must be one of {list(FUSION_RULES)}; "
                f"got {self.fusion_rule!r}"
            )


class LiveRecognition:
    """A loaded model with its recognizer (reused buffers) and tracker (bounded state).

    Parameters
    ----------
    settings : RecognitionSettings
    model : fitted model, optional
        Already loaded (tests); read from ``settings.model`` otherwise, with its settings.
    """

    def __init__(self, settings: RecognitionSettings, model: Any = None) -> None:
        settings.check()
        signature: dict[str, str] = {}
        if model is None:
            model, signature = load_model(settings.model)
        options: dict[str, Any] = {"mode": settings.mode, **signature}
        if settings.background:
            options["background"] = settings.background
        if settings.min_size:
            options["min_size"] = settings.min_size
        self.settings = settings
        self.model = model
        self.classes = np.asarray(model.classes_).astype(str)
        # each frame on its own, as `classify` reads it: seeding the support search with the
        # previous frame's plane changes the convexity regions of a moving camera (and saved
        # no time on the desk frames measured)
        self.recognizer = FrameRecognizer(model, reuse_plane=False, **options)
        self.tracker = Tracker(
            model.classes_,
            gate=settings.gate,
            rule=settings.fusion_rule,
            max_missed=settings.max_missed,
        )
        self.index = 0

    def step(self, frame: Frame, header: FrameHeader) -> tuple[WatchedFrame, Any, Any]:
        """Recognize and track one frame: ``(watched, Detection3DArray, MarkerArray)``."""
        objects = self.recognizer(frame)
        labels = self.recognizer.labels
        assert labels is not None  # set by every call
        name = f"t={header.stamp_ns / 1e9:.6f}"
        watched = follow(
            self.tracker, self.classes, self.index, name, objects, labels, frame, header
        )
        self.index += 1
        _, detections, markers = frame_messages(watched)
        return watched, detections, markers
