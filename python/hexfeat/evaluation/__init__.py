"""Evaluation: confusion tables, grouped cross-validation of servo datasets, the BorealTC
evaluation and the Hoffmann et al. 2014 study.

- :mod:`~hexfeat.evaluation.confusion`: confusion tables in the papers' layout;
- :mod:`~hexfeat.evaluation.folds`: the one cross-validation road (leave one group out,
  grouped k-fold, repeated stratified k-fold; every fold's predictions) that the servo,
  BorealTC, nested grouped and study evaluations all use;
- :mod:`~hexfeat.evaluation.cross_validation`: 10-fold and leave-one-location-out
  evaluation of servo datasets;
- :mod:`~hexfeat.evaluation.borealtc`: the BorealTC reader and evaluation;
- :mod:`~hexfeat.evaluation.study`: ``GaitConditionedClassifier``, PCA and the modality
  table; :mod:`~hexfeat.evaluation.selection`: forward selection (naive Bayes or the
  SVM scoring itself) and the selection table;
- :mod:`~hexfeat.evaluation.novelty`, :mod:`~hexfeat.evaluation.score_pooling`,
  :mod:`~hexfeat.evaluation.calibration`, :mod:`~hexfeat.evaluation.pooled`,
  :mod:`~hexfeat.evaluation.fusion`: unknown terrain, its score pooled over a run's
  windows, recalibration, the naive Bayes + logistic regression pool, the Bayes filter
  (docs/math.md §6–9); :mod:`~hexfeat.evaluation.run_nuisance`: how far the runs of a
  terrain are from each other against the terrains, and whether that carries over to a
  new run;
- :mod:`~hexfeat.evaluation.plots`: matplotlib figures (the ``plots`` extra; imported on
  use).

Nothing here prints; the commands in :mod:`hexfeat.cli` do.
"""
