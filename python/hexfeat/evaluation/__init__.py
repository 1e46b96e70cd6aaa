"""Evaluation: confusion tables, grouped cross-validation of servo datasets, the BorealTC
evaluation and the Hoffmann et al. 2014 study.

- :mod:`~hexfeat.evaluation.confusion`: confusion tables in the papers' layout;
- :mod:`~hexfeat.evaluation.cross_validation`: 10-fold and leave-one-location-out
  evaluation of servo datasets;
- :mod:`~hexfeat.evaluation.borealtc`: the BorealTC reader and evaluation;
- :mod:`~hexfeat.evaluation.study`: ``GaitConditionedClassifier``, forward selection,
  PCA and the modality table;
- :mod:`~hexfeat.evaluation.plots`: matplotlib figures (the ``plots`` extra; imported on
  use).

Nothing here prints; the commands in :mod:`hexfeat.cli` do.
"""
