"""The typed result of :func:`motionprior.reconstruct`."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from ..camera.models import FittedCamera
from .config import ReconstructConfig
from .image_detail import DetailGains


@dataclass
class Reconstruction:
    """3D motion lifted from 2D points.

    ``T`` frames, ``J = 20`` joints, ``N`` snippets (windows of ``L`` frames), ``K`` components.

    Attributes:
        joints3d: ``(T, J, 3)`` metres, camera frame: x right, y down, z away from the camera.
            Orthographic camera: depth known up to one offset for the sequence (the mean pelvis
            depth is 0). Pinhole camera: absolute depth (``z > 0``), the person's size from
            ``subject_height`` or the prior's body sizes.
        joint_std: ``(T, J)`` posterior standard deviation per joint and axis (the root of the
            trace of its 3x3 covariance over 3), metres, under the chosen component, blended
            over the overlapping windows. It is the pose's uncertainty in each window's
            canonical frame, whose origin is the pelvis of the window's middle frame: it leaves
            out the camera's (the rotation, scale and translation are held at their MAP) and
            the sequence's depth offset, which orthography does not observe. So the pelvis's
            std is smallest where a window's middle frame weighs most.
        theta: ``(N,)`` yaw of every snippet about the vertical axis, radians: the body's
            heading relative to the camera's.
        scale: ``(N,)`` pixels per metre (orthographic: one for the sequence; pinhole: each
            window's focal length over its depth).
        translation: ``(N, 2)`` image translation ``v``, pixels (pinhole: in the window's
            view, whose principal point is 0).
        window_starts: ``(N,)`` first frame of every snippet (an input frame; with ``fps``
            another rate than the prior's, the nearest one to the snippet's start).
        component: ``(N,)`` the chosen mixture component.
        responsibilities: ``(N, K)`` posterior component probabilities, over the components the
            final E-step solved in full (0 for the others: see ``exact_screen_dim``).
        inlier_prob: ``(T, J)`` probability that each 2D point is an inlier (0 where missing).
        snippet_log_posterior: ``(N,)`` eq. (2) log-posterior of each chosen snippet, nats
            (for a chosen hypothesis that the final E-step kept back, ``exact_hypothesis_gap``,
            the ranking's score shifted to the full solve's; 0-1 of 59 windows on the benchmark
            walk).
        log_posterior: their sum, nats.
        contacts: ``(T, 2)`` detected (left, right) foot contacts, or ``None``.
        fps: frame rate of the per-frame fields: the input's ``fps`` given to
            :func:`~motionprior.reconstruct`, else the prior's.
        bone_factors: ``(J,)`` ratio of each bone (joint to parent) of the 2D source to the
            prior's, given back to ``joints3d`` (all 1 with ``adapt_proportions=False``).
        config: the options used.
        detail: the input's measured noise level and the gains with which the image detail
            was given back (:class:`~motionprior.reconstruct.image_detail.DetailGains`), or
            ``None`` with ``restore_detail=False``.
        camera: the :class:`~motionprior.camera.FittedCamera`: the model, its tilt, and for a
            pinhole camera the focal length and the lens's height above the ground, with which
            of them were estimated.
    """

    joints3d: torch.Tensor
    joint_std: torch.Tensor
    theta: torch.Tensor
    scale: torch.Tensor
    translation: torch.Tensor
    window_starts: torch.Tensor
    component: torch.Tensor
    responsibilities: torch.Tensor
    inlier_prob: torch.Tensor
    snippet_log_posterior: torch.Tensor
    log_posterior: float
    contacts: torch.Tensor | None
    fps: float
    config: ReconstructConfig
    bone_factors: torch.Tensor | None = None
    detail: DetailGains | None = None
    camera: FittedCamera | None = None

    @property
    def num_frames(self) -> int:
        return int(self.joints3d.shape[0])

    def world_joints(self) -> torch.Tensor:
        """``(T, J, 3)`` float64 metres in the world frame of :attr:`camera`: Y up, heading as
        the camera looked (yaw 0, the camera looking along -Z), ``camera.to_world(joints3d)``.
        Pinhole camera: the ground at ``y = 0`` and the lens at ``(0, height, 0)``, so the
        root's ``x, z`` is a floor plan in metres. Orthographic: the tilt undone, no
        translation (the depth is relative).

        Example:
            >>> res = mp.reconstruct(points2d, prior, camera=mp.PinholeCamera((1920, 1080)))   # doctest: +SKIP
            >>> floor_plan = res.world_joints()[:, 0, [0, 2]]                                # doctest: +SKIP
        """
        camera = self.camera if self.camera is not None else FittedCamera(
            "orthographic", self.config.pitch, self.config.roll)
        return camera.to_world(self.joints3d)

    def save_bvh(self, path, fps: float | None = None, units: str = "cm"):
        """Write the motion as a BVH file, atomically, on constant bone lengths (the mean of
        each bone): :func:`~motionprior.io.bvh_export.write_bvh` of :meth:`world_joints`.

        Args:
            path: a ``.bvh`` file; fps: the frame rate (default: the prior's, :attr:`fps`);
            units: ``"cm"`` (what :func:`motionprior.load_motion` reads back), ``"m"``,
            ``"mm"`` or ``"inch"``.

        Returns:
            ``(T, J, 3)`` float64 numpy metres: the world motion the file encodes.

        Example:
            >>> res = mp.reconstruct(points2d, prior)                              # doctest: +SKIP
            >>> res.save_bvh("out/motion.bvh")                                     # doctest: +SKIP
            >>> mp.load_motion("out/motion.bvh", fps="native").joints.shape        # doctest: +SKIP
            (120, 20, 3)
        """
        from ..io.bvh_export import write_bvh

        return write_bvh(path, self.world_joints().numpy(), self.fps if fps is None else fps, units=units)
