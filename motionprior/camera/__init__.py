"""Camera models, their projections, and the world frame results are expressed in.

* :mod:`~motionprior.camera.orthographic`: the paper's orthographic render and the tilt and
  yaw rotations every model shares;
* :mod:`~motionprior.camera.pinhole`: rays, perspective projection, and the per-window views
  that keep the closed-form E-step under perspective;
* :mod:`~motionprior.camera.models`: :class:`OrthographicCamera` and :class:`PinholeCamera`
  (what :func:`motionprior.reconstruct` takes) and :class:`FittedCamera` (what it returns).
"""

from .models import FittedCamera, OrthographicCamera, PinholeCamera
from .orthographic import (camera_to_world, project, projection_matrix, tilt_matrix, to_camera, world_to_camera,
                           yaw_matrix)
from .pinhole import default_focal, focal_from_fov, fov_from_focal, perspective_project, rays

__all__ = ["FittedCamera", "OrthographicCamera", "PinholeCamera", "camera_to_world", "default_focal",
           "focal_from_fov", "fov_from_focal", "perspective_project", "project", "projection_matrix", "rays",
           "tilt_matrix", "to_camera", "world_to_camera", "yaw_matrix"]
