"""Every section of docs/results.md, in page order."""

from __future__ import annotations

from dataclasses import replace

from .classifier import (
    headline_bench_classifier,
    render_bench_cascade,
    render_bench_classifier,
    render_segmented,
    render_select_preset,
)
from .clutter import headline_parts, render_clutter, render_containers, render_parts
from .core import RULES, Section
from .cues import render_study_surface_cues
from .experiment import headline_experiment, render_experiment, render_fusion_rejection
from .live import headline_ros_node, render_node_stop, render_ros_node
from .protocol import headline_shift_protocol, render_shift_protocol
from .rules import (
    render_select_robust,
    render_select_robust2,
    render_select_robust3,
    render_select_robust4,
    render_select_robust5,
    render_select_robust6,
    render_select_robust7,
    render_select_robust8,
    render_select_robust9,
    render_select_robust10,
    render_select_robust11,
    render_select_robust12,
    render_select_robust13,
    render_select_robust14,
    render_select_robust15,
    render_select_robust16,
    render_select_robust17,
    render_select_robust18,
    render_select_robust19,
    render_select_robust20,
    render_study_novelty,
)
from .scenes import (
    headline_background,
    headline_scenes_surface,
    render_scenes,
    render_scenes_surface,
    render_select_background,
)
from .speed import (
    headline_soak,
    headline_speed,
    headline_startup,
    render_kernels,
    render_soak,
    render_speed,
    render_startup,
)

SECTIONS: list[Section] = [
    Section(
        "Label sets on every rotation of the honest split",
        ("shift_protocol.json",),
        "nice .venv/bin/python benchmarks/shift_protocol.py --data ../shared/data",
        render_shift_protocol,
        headline_shift_protocol,
    ),
    Section(
        "Recognition on segmented regions",
        ("shift_protocol_segmented.json",),
        "nice .venv/bin/python benchmarks/shift_protocol_segmented.py",
        render_segmented,
    ),
    Section(
        "Scenes: what is stated about every region",
        ("bench_scenes.json",),
        "nice .venv/bin/python benchmarks/bench_scenes.py --data ../shared/data",
        render_scenes,
    ),
    Section(
        "Scenes with the surface cues",
        ("bench_scenes_surface.json", "bench_scenes.json"),
        "nice .venv/bin/python benchmarks/bench_scenes.py --data ../shared/data "
        "--preset robust-surface --out benchmarks/bench_scenes_surface.json",
        render_scenes_surface,
        headline_scenes_surface,
    ),
    Section(
        "Background regions: a learned score beside the hand-set tests",
        ("select_background.json",),
        "nice .venv/bin/python benchmarks/select_background.py --data ../shared/data",
        render_select_background,
        headline_background,
    ),
    Section(
        "Segmentation in clutter",
        ("bench_clutter.json",),
        "nice .venv/bin/python benchmarks/bench_clutter.py",
        render_clutter,
    ),
    Section(
        "Containers and objects of several parts",
        ("bench_containers.json",),
        "python benchmarks/bench_containers.py",
        render_containers,
    ),
    Section(
        "The part join: a handle joins its mug",
        ("bench_parts.json",),
        "nice .venv/bin/python benchmarks/bench_clutter.py --parts",
        render_parts,
        headline_parts,
        in_headline=True,
    ),
    Section(
        "Speed against a C baseline",
        ("bench_speed.json", "bench_speed_previous.json"),
        "nice .venv/bin/python benchmarks/bench_speed.py",
        render_speed,
        headline_speed,
    ),
    Section(
        "Start-up of a command",
        ("bench_startup.json",),
        "python benchmarks/bench_startup.py --importtime",
        render_startup,
        headline_startup,
    ),
    Section(
        "Compiled and just-in-time kernels per frame",
        ("bench_kernels.json",),
        "python benchmarks/bench_kernels.py",
        render_kernels,
    ),
    Section(
        "Long runs",
        ("soak_watch.json", "soak_watch_compiled.json", "soak_100k.json"),
        "python benchmarks/soak_watch.py --frames 100000 --kernels compiled; "
        "python benchmarks/soak.py --frames 100000 --source shared",
        render_soak,
        headline_soak,
    ),
    Section(
        "The live node under a camera stream",
        ("bench_ros_node.json",),
        "nice -n 10 .venv-ros/bin/python benchmarks/bench_ros_node.py",
        render_ros_node,
        headline_ros_node,
    ),
    Section(
        "Stopping the live node",
        ("bench_node_stop.json",),
        "nice -n 10 .venv-ros/bin/python benchmarks/bench_node_stop.py",
        render_node_stop,
    ),
    Section(
        "Several views and unknown objects",
        ("fusion_rejection.json",),
        "nice .venv/bin/python benchmarks/fusion_rejection.py --data ../shared/data",
        render_fusion_rejection,
    ),
    Section(
        "Prediction speed of the classifier",
        ("bench_classifier.json",),
        "NUMBA_NUM_THREADS=1 nice python benchmarks/bench_classifier.py --threads 1 "
        "--data ../shared/data --real-only",
        render_bench_classifier,
        headline_bench_classifier,
    ),
    Section(
        "The cascade against the exact stage",
        ("bench_cascade.json",),
        "nice .venv/bin/python benchmarks/bench_cascade.py --data ../shared/data",
        render_bench_cascade,
    ),
    Section(
        "The paper's experiment on the honest and the random split",
        ("experiment.json",),
        "nice .venv/bin/python benchmarks/experiment.py --data ../shared/data",
        render_experiment,
        headline_experiment,
    ),
]

# The selection rules' records (docs/rules.md): how each default was weighed.
_RULE_SECTIONS: list[Section] = [
    Section(
        "Surface cues of the region's points",
        ("study_surface_cues.json",),
        "nice .venv/bin/python benchmarks/study_surface_cues.py --data ../shared/data",
        render_study_surface_cues,
    ),
    Section(
        "Thresholds per class under the pseudo-instance groups",
        ("select_robust20.json",),
        "nice .venv/bin/python benchmarks/select_robust20.py --data ../shared/data",
        render_select_robust20,
    ),
    Section(
        "Calibration groups with the desk in the loss",
        ("select_robust19.json",),
        "nice .venv/bin/python benchmarks/select_robust19.py --data ../shared/data",
        render_select_robust19,
    ),
    Section(
        "The novelty bound under the new calibration groups",
        ("select_robust18.json",),
        "nice .venv/bin/python benchmarks/select_robust18.py --data ../shared/data",
        render_select_robust18,
    ),
    Section(
        "Calibration groups of the scene views",
        ("select_robust17.json",),
        "nice .venv/bin/python benchmarks/select_robust17.py --data ../shared/data",
        render_select_robust17,
    ),
    Section(
        "The novelty test's distance",
        ("select_robust16.json",),
        "nice .venv/bin/python benchmarks/select_robust16.py --data ../shared/data",
        render_select_robust16,
    ),
    Section(
        "Colour and size weights with new physical objects",
        ("select_robust15.json",),
        "nice .venv/bin/python benchmarks/select_robust15.py --data ../shared/data",
        render_select_robust15,
    ),
    Section(
        "New physical objects hidden inside the training sides",
        ("select_robust14.json",),
        "nice .venv/bin/python benchmarks/select_robust14.py --data ../shared/data",
        render_select_robust14,
    ),
    Section(
        "How the form group's weight was set",
        ("select_robust13.json",),
        "nice .venv/bin/python benchmarks/select_robust13.py --data ../shared/data",
        render_select_robust13,
    ),
    Section(
        "How the form cues were weighed as a fifth group",
        ("select_robust12.json",),
        "nice .venv/bin/python benchmarks/select_robust12.py --data ../shared/data",
        render_select_robust12,
    ),
    Section(
        "How the exemplars kept were weighed again",
        ("select_robust11.json",),
        "nice .venv/bin/python benchmarks/select_robust11.py --data ../shared/data",
        render_select_robust11,
    ),
    Section(
        "How the membership coverage was weighed beside the novelty bound",
        ("select_robust10.json",),
        "nice .venv/bin/python benchmarks/select_robust10.py --data ../shared/data",
        render_select_robust10,
    ),
    Section(
        "How the novelty bound was weighed against the baselines on their own representation",
        ("select_robust9.json",),
        "nice .venv/bin/python benchmarks/select_robust9.py --data ../shared/data",
        render_select_robust9,
    ),
    Section(
        "How the novelty bound was checked again with the weighed groups",
        ("select_robust8.json",),
        "nice .venv/bin/python benchmarks/select_robust8.py --data ../shared/data",
        render_select_robust8,
    ),
    Section(
        "How the feature groups were weighed",
        ("select_robust7.json",),
        "nice .venv/bin/python benchmarks/select_robust7.py --data ../shared/data",
        render_select_robust7,
    ),
    Section(
        "How the novelty test in each class's own spread was weighed",
        ("select_robust6.json",),
        "nice .venv/bin/python benchmarks/select_robust6.py --data ../shared/data",
        render_select_robust6,
    ),
    Section(
        "How the robust preset's novelty bound was checked against the baselines",
        ("select_robust5.json",),
        "nice .venv/bin/python benchmarks/select_robust5.py --data ../shared/data",
        render_select_robust5,
    ),
    Section(
        "How the robust preset's exemplars and novelty bound were checked again",
        ("select_robust4.json",),
        "nice .venv/bin/python benchmarks/select_robust4.py --data ../shared/data",
        render_select_robust4,
    ),
    Section(
        "Novelty scores on the inner folds",
        ("study_novelty.json",),
        "nice .venv/bin/python benchmarks/study_novelty.py --data ../shared/data",
        render_study_novelty,
    ),
    Section(
        "How the robust preset's novelty bound was chosen",
        ("select_robust3.json",),
        "nice .venv/bin/python benchmarks/select_robust3.py --data ../shared/data",
        render_select_robust3,
    ),
    Section(
        "How the robust preset was re-chosen: exemplars, representation, form cues",
        ("select_robust2.json",),
        "nice .venv/bin/python benchmarks/select_robust2.py --data ../shared/data",
        render_select_robust2,
    ),
    Section(
        "How the robust preset was chosen",
        ("select_robust.json",),
        "nice .venv/bin/python benchmarks/select_robust.py --data ../shared/data",
        render_select_robust,
    ),
    Section(
        "How the previous robust preset was chosen",
        ("select_preset.json",),
        "nice .venv/bin/python benchmarks/select_preset.py --data ../shared/data",
        render_select_preset,
    ),
]

SECTIONS += [replace(section, page=RULES) for section in _RULE_SECTIONS]
