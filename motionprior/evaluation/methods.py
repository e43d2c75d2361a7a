"""The methods of the real-camera protocol, each ``case -> (RealPrediction, seconds)`` (the
seconds of its default prediction, for the frames/s column).

* :func:`ours`: :func:`~motionprior.reconstruct` with a :class:`~motionprior.PinholeCamera`
  of the image size (focal length and tilt estimated), again told the focal length, and that
  lift scaled to the person's known height;
* :func:`ours_orthographic`: the paper's orthographic lift, placed in the camera like a
  baseline;
* :func:`relative_lifter`: any lifter of pelvis-relative poses (the MLP, the temporal
  convolution, the nearest snippet, the flat body) put at the translation per frame that best
  reprojects it with the focal length it is given: the peers' guess, or the true one
  (:func:`~motionprior.baselines.tcn_lifter.place_in_camera`).
"""

from __future__ import annotations

import time
from typing import Callable

import torch

from ..camera.models import PinholeCamera
from ..camera.pinhole import default_focal
from ..reconstruct.perspective import height_scale
from ..skeleton import JOINT_INDEX
from .real_camera import CameraCase, RealPrediction

_PELVIS = JOINT_INDEX["pelvis"]
Method = Callable[[CameraCase], tuple[RealPrediction, float]]


def _at_height(joints: torch.Tensor, height: float) -> torch.Tensor:
    """``joints`` scaled about the lens to a standing height of ``height`` metres (the image kept)."""
    return joints * height_scale(joints, height)


def ours(prior, config=None, **options) -> Method:
    """The package's pinhole lift (module docstring); ``options`` override ``config``'s fields."""
    from ..reconstruct import reconstruct

    def run(case: CameraCase):
        size = case.camera.image_size
        t0 = time.perf_counter()
        res = reconstruct(case.points2d, prior, config=config, camera=PinholeCamera(size), **options)
        seconds = time.perf_counter() - t0
        known = reconstruct(case.points2d, prior, config=config, camera=PinholeCamera(size, focal=case.camera.focal),
                            **options).joints3d.double()
        cam = res.camera
        return RealPrediction(res.joints3d.double(), known, _at_height(known, case.subject_height), cam.pitch,
                              cam.roll, cam.focal), seconds

    return run


def _placed(rel: torch.Tensor, case: CameraCase) -> RealPrediction:
    from ..baselines.tcn_lifter import place_in_camera

    W, H = case.camera.image_size
    center = (W / 2.0, H / 2.0)
    rel = rel.to(torch.float64)
    rel = rel - rel[:, _PELVIS:_PELVIS + 1]
    guess = place_in_camera(rel, case.points2d, default_focal((W, H)), center)
    known = place_in_camera(rel, case.points2d, case.camera.focal, center)
    return RealPrediction(guess, known, _at_height(known, case.subject_height))


def relative_lifter(lift: Callable[[torch.Tensor, tuple[int, int]], torch.Tensor]) -> Method:
    """A baseline from ``lift(points2d (T, J, 2), image_size) -> (T, J, 3)`` camera-frame joints
    (any translation): placed in the camera by reprojection (module docstring)."""

    def run(case: CameraCase):
        t0 = time.perf_counter()
        rel = lift(case.points2d, case.camera.image_size)
        seconds = time.perf_counter() - t0
        return _placed(rel, case), seconds

    return run


def ours_orthographic(prior, config=None, **options) -> Method:
    """The paper's orthographic lift of the same 2D, placed in the camera like a baseline."""
    from ..reconstruct import reconstruct

    return relative_lifter(lambda p, size: reconstruct(p, prior, config=config, **options).joints3d)
