"""The errors and warnings of the ARPlace package."""

from __future__ import annotations


class ExtrapolationWarning(UserWarning):
    """An object pose lies outside the range of object poses the model was learned from."""


class EmptyRegionError(ValueError):
    """An object pose has no successful trial (or no closed success region) to learn from."""


class ModelFileError(ValueError):
    """A model file is missing, corrupt, of another kind or of another format version."""
