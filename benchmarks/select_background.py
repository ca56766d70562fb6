"""Background regions: a learned score beside the hand-set tests, chosen by a committed rule.

Run from the repository root (real captures in ../shared/data)::

    nice .venv/bin/python benchmarks/select_background.py [--data ../shared/data]

It writes ``benchmarks/select_background.json``; ``benchmarks/make_results.py`` renders it.

The question: can a score learned from a region's geometry and signature tell background
regions (walls, table pieces, papers, fragments) from objects better than the hand-set tests of
`rgbd_rbf.features.BackgroundRule` (each a threshold, combined by OR), under the same
constraint — at most 2 % of objects lost? Frames, region roles, the two filter rotations and
the score are ``benchmarks/bench_scenes.py``'s (imported, not copied).

Regions and their features
--------------------------
Every frame of ``bench_scenes`` (the 49 UW desk_1 frames, every organized mOSD frame) is
recognized once by `rgbd_rbf.recognition.FrameRecognizer` with every background test off and
the settings of a model trained by ``rgbd-rbf train`` with its defaults (the regions, their
geometry and signatures do not depend on which rows trained it; the label sets are not used
here). Each region's features, all of which the pipeline already has at no extra pass:

- what `rgbd_rbf.features.RegionGeometry` holds: ``depth`` (mean, m), ``extent`` (longest
  box side, m), ``top`` and ``base`` (above the support, m; NaN without a support),
  ``border`` (share of the bounding box's side on the camera's border), ``thickness``
  (shortest box side over longest), ``attached`` (share of the outline running into other
  regions without a depth gap);
- the 12-number signature (`rgbd_rbf.features.SIGNATURE_NAMES`: box sides, mass variances,
  mean colour, colour variances);
- ``pixels``: the region's pixel count in the label image.

Fixed transform (fitted on the rows a model is fitted on, stored as plain numbers):
``log(x + c)`` for the positive scales (``depth``, ``extent``, ``thickness``, ``size_1..3``,
``mass_1..3``, ``colour_var_1..3``, ``pixels``; ``c`` = 1 % of the column's median over the
fitted rows, so a zero stays finite), the other columns as they are; every column then
standardised (mean, standard deviation over the fitted rows; a constant column scaled by 1);
NaN replaced by 0 after standardising, and one indicator column (1 = missing) for every
column with a NaN among the fitted rows.

Candidates
----------
(a) ``hand``: the hand-set tests, their thresholds chosen by ``bench_scenes.select_rule`` (its
    :data:`GRID`, its criterion and tie-breaks, ≤ 0.02 of objects lost, its per-class
    constraint on the training rows).
(b) ``logistic``: logistic regression (scikit-learn ``LogisticRegression``, L2, ``C=1``,
    lbfgs, 2000 iterations) on the transformed features; label 1 = background (mOSD
    background and desk unlabelled regions), 0 = object; desk *part* regions (another region
    of a labelled box) are left out of the fit, as the score leaves them out. Row weights: the
    objects together weigh as much as the background rows, and mOSD background and desk
    unlabelled regions weigh half of that each (the score is their mean; the desk holds
    twenty times more such regions). A region is marked when its probability is at least the
    threshold. Storable as plain numbers (the transform, coefficients, intercept, threshold).
(c) ``probe``: ``HistGradientBoostingClassifier`` (scikit-learn defaults, ``random_state=0``),
    same features, rows, weights and threshold rule — reported only, never chosen: it shows
    where the frontier of these features lies, not something to ship.

SELECTION RULE (written and committed before any run of this script)
--------------------------------------------------------------------
- Filter rotations, region roles, *objects lost*, the score (mean of the share of mOSD
  background regions marked and the share of desk unlabelled regions marked) and the tuning
  / report sides are ``bench_scenes``'s: ``A`` tunes on the mOSD frames at even positions of
  each (split, scene category) list and on desk frames 1–49, and reports on the others; ``B``
  swaps the sides.
- Inner folds on each tuning side, 5, grouped by frame and scene: the tuning side's desk
  frames (a hand-held sweep: neighbours are near-duplicates), in order, in 5 contiguous
  blocks, block *k* in fold *k*; its mOSD frames, sorted by (split, scene category, frame
  number), dealt to folds 0–4 in turn. Every region of a frame is in its frame's fold.
- Out-of-fold (OOF) figures: each fold's regions are scored or marked by a candidate fitted
  on the other four folds. ``hand``: ``select_rule`` is run on the other four folds and its
  choice marks the held-out fold. ``logistic`` and ``probe``: fitted on the other four folds
  (transform too); the threshold is one number for the side: the lowest threshold at which
  (i) the pooled OOF objects lost ≤ 0.02 and (ii) under every fold's model, every training
  class loses ≤ 0.02 of its training rows (below). The candidate's OOF score is the score of
  the OOF marks (hand) or at that threshold (learned); no threshold meeting both: nothing is
  marked (score 0).
- Per-class constraint on training rows (the ``all`` layout's rows, every class the models
  are trained on, as ``bench_scenes``): crops have no scene depth, no support, no frame
  border, no neighbours and no label image, so ``depth``, ``top``, ``base``, ``border``,
  ``attached`` and ``pixels`` cannot be measured on them; a crop is scored with those set to
  the median of the object regions among the fitted rows (a typical object of the scenes:
  standing on the support, at a typical depth, as large in the image as a typical object) and
  with its measured ``extent`` (``size_1``), ``thickness`` (``size_3 / size_1``) and its 12
  signature numbers. For ``hand`` the constraint is ``select_rule``'s (only ``large``,
  ``small`` and ``thin`` apply to crops).
- Choice per rotation: the candidate, among ``hand`` and ``logistic``, with the higher OOF
  score (a tie goes to ``hand``, the simpler); the OOF objects lost is reported beside it.
- Refit on the whole tuning side: ``hand`` by ``select_rule`` on it; ``logistic`` and
  ``probe`` fitted on it with the OOF threshold, raised if needed to the lowest threshold at
  which the refitted model loses ≤ 0.02 of every training class's rows.
- Report side, looked at once: objects lost (pooled, mOSD, desk), mOSD background marked,
  desk unlabelled marked, desk parts marked, the unmarked background by kind — for every
  candidate, chosen or not. Target: ≥ 0.9 of background marked with ≤ 0.02 of objects lost.
- Also written (not used by the choice): each learned candidate's OOF frontier (the best OOF
  score at objects lost ≤ 0, 0.01, 0.02, 0.05, 0.1, without the per-class constraint), the
  whole-side refit's in-sample figures, the refitted logistic model as plain numbers.
- The package default is not changed by this script.
- History, for honesty: the report sides of both rotations were seen by ``bench_scenes``'s
  runs of the hand rule (four rule versions), so the ``hand`` report figures are of frames
  already looked at, and those looks shaped the hand-set tests this script's features
  include. The learned candidates' report figures are their first look at those frames.
"""
