"""Baselines for the reconstruction evaluation: 2D points ``(T, J, 2)`` pixels -> ``(T, J, 3)``.

Every baseline takes ``points2d`` ``(T, 20, 2)`` in pixels (u right, v down; NaN marks a
missing point) and returns ``joints3d`` ``(T, 20, 3)`` in metres in the camera frame of
:mod:`motionprior.camera` (x right, y down, z away from the camera), up to a translation (the
metrics align the pelvis). None is told the image scale:

* :func:`flat_lift`: every point at depth 0, metres from the scale that
  :func:`estimate_scale` reads off the 2D segment lengths;
* :class:`MLPLifter` (:func:`train_mlp_lifter`): Martinez et al. 2017, per frame;
* :class:`NearestSnippetLifter`: the training snippet (and yaw) whose render explains each
  11-frame window best.

Example:
    >>> import math, torch
    >>> from motionprior.baselines import flat_lift, NearestSnippetLifter
    >>> from motionprior.camera import project
    >>> from motionprior.synth import generate_dataset
    >>> from motionprior.snippets import make_snippets
    >>> m = generate_dataset(1, 1, num_frames=20, seed=0)[0]
    >>> uv = project(torch.as_tensor(m.joints), torch.tensor(1.0), torch.tensor(120.0), torch.zeros(2))
    >>> flat_lift(uv).shape, NearestSnippetLifter(make_snippets(m)).lift(uv).shape
    (torch.Size([20, 20, 3]), torch.Size([20, 20, 3]))
"""

from .flat import (DEFAULT_BONE_LENGTHS, SCALE_BONES, estimate_scale, fill_missing, flat_lift,
                   reference_lengths)
from .mlp_lifter import MLPLifter, MLPTrainConfig, train_mlp_lifter
from .nearest import NearestSnippetLifter, SnippetMatch

__all__ = ["DEFAULT_BONE_LENGTHS", "MLPLifter", "MLPTrainConfig", "NearestSnippetLifter",
           "SCALE_BONES", "SnippetMatch", "estimate_scale", "fill_missing", "flat_lift",
           "reference_lengths", "train_mlp_lifter"]
