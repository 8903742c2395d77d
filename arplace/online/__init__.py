"""The on-line ARPlace computation, with numpy only (no scikit-learn, no simulator).

- `model`: `Model` and `ArmModel` (the Generalized Success Model of section 3.4) and the Monte
  Carlo computation of an ARPlace from an object belief (sections 4.1, 4.2).
- `place`: `ARPlace`, and how places combine: `merge`, `union`, `with_cost` (section 4.4).
- `conditioning`: conditioning a place on the robot's position uncertainty (section 4.3).
- `raster`: the cell lattice and the rasterising of boundaries onto it.
- `pdm`, `regression`: the Point Distribution Model and the quadratic regression a model is
  made of; `arplace.learning` calls their `fit` (the regression's imports scikit-learn then).
- `learning_report`: what learning found, kept in the model file.
- `conditions`: the situations a model was learned in (robot, trial noise, table heights).
- `modelfile`: the model file format (`save_model`, `load_model`) and `shared_model`, the one
  cache of loaded models.
- `validate`: argument checks of the on-line functions.

Nothing is imported here; `import arplace.online.model` loads numpy only.
"""
