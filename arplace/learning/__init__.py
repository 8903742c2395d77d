"""Learning a Generalized Success Model from labelled trials, with scikit-learn (sections 3.1-3.4).

- `learn`: `learn(*datasets) -> Model`, `LearnParams`, `dataset_hash`.
- `svm`: the classifier of one object pose's trials (`SVMParams`, `fit_classifier`).
- `boundary`: its success region as one closed contour.
- `landmarks`: 20 landmarks in correspondence on every contour (`LandmarkParams`).
- `accuracy`: cross-validated accuracies and the learning curve.

The model learned is made of `arplace.online` pieces (PDM, regression, `ArmModel`). Nothing is
imported here; scikit-learn is imported by the functions that fit.
"""
