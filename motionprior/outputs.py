"""Writing a video reconstruction to a folder: arrays, JSON, BVH, videos and a summary plot
(:func:`write_outputs`; :func:`write_motion` writes the 3D files alone, as ``motionprior lift`` does).

Everything is computed first and each file is written atomically, so a failure leaves no
half-written file behind.

Files (``out/``):

=================  ==========================================================================
``track.npz/json``  the 2D track: points ``(T, J, 2)`` px, confidence, patch parameters
``motion3d.npz``    ``joints3d`` ``(T, J, 3)`` m, camera frame, on constant bone lengths (what the
                    BVH holds); ``joints3d_raw`` (the reconstruction itself), ``joint_std``,
                    ``joints_world`` (Y up), per-snippet cameras, diagnostics
``motion3d.json``   the same joints, names and frames as JSON
``motion.bvh``      the motion on a skeleton with the mean bone lengths (opens in Blender)
``overlay.mp4``     the tracked patch model over the frames
``turntable.mp4``   the frames beside the 3D skeleton seen from a turning viewpoint
``summary.png``     uncertainty, confidence and depth over time, and a few poses (gravity-aligned)
``floor_plan.png``  the root's path on the floor from above, with the camera
``preview.jpg``     two moments: the overlay beside the turned 3D view
=================  ==========================================================================
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from .atomic import atomic_write, atomic_write_json
from .errors import MotionPriorError
from .skeleton import JOINT_NAMES

def camera_to_world(joints: np.ndarray, pitch: float = 0.0, roll: float = 0.0) -> np.ndarray:
    """``(T, J, 3)`` camera-frame metres -> world metres (Y up, the camera looking along -Z,
    the known camera ``pitch`` and ``roll`` undone): :func:`motionprior.camera.camera_to_world`
    as numpy."""
    from .camera import camera_to_world as to_world

    return to_world(np.asarray(joints, dtype=np.float64), pitch, roll).numpy()


def fitted_camera(res):
    """The :class:`~motionprior.camera.FittedCamera` of a reconstruction (the config's tilt for a
    result made before reconstructions carried one)."""
    from .camera.models import FittedCamera

    return res.camera if res.camera is not None else FittedCamera("orthographic", res.config.pitch, res.config.roll)


def level_joints(res) -> np.ndarray:
    """``(T, J, 3)`` float64: the reconstruction as a level camera at the same place and heading
    would see it (x right, y down along gravity, z away): its world joints with Y and Z turned
    back, so that views drawn from it stand on a level floor whatever the camera's tilt."""
    return (fitted_camera(res).to_world(res.joints3d).numpy() * np.array([1.0, -1.0, -1.0]))


def floor_plan(res, fps: float):
    """:func:`~motionprior.viz.skeleton3d.floor_plan_figure` of a reconstruction."""
    from .viz.skeleton3d import floor_plan_figure

    cam = fitted_camera(res)
    width = None if cam.image_size is None else cam.image_size[0]
    return floor_plan_figure(cam.to_world(res.joints3d).numpy(), fps, cam.height,
                             cam.focal if np.isfinite(cam.focal) else None, width)


def check_writable(out: str | Path) -> Path:
    """Fail with a clear error, before any work is done, where the folder ``out`` cannot be
    made and written; nothing is created (a failure later leaves no empty folder behind)."""
    out = Path(out)
    base = out
    while not base.exists() and base.parent != base:  # the nearest existing ancestor
        base = base.parent
    if not base.is_dir():
        raise MotionPriorError(f"output folder {out} cannot be written: {base} is not a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=".motionprior_write_test", dir=base)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise MotionPriorError(f"output folder {out} cannot be written: {e.strerror or e}") from e
    return out


def make_output_folder(out: str | Path) -> Path:
    """:func:`check_writable`, then create ``out`` (with its parents)."""
    out = check_writable(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise MotionPriorError(f"output folder {out} cannot be written: {e.strerror or e}") from e
    return out


def render_views(result, frames: np.ndarray) -> dict[str, np.ndarray]:
    """The overlay and turntable videos of a video reconstruction, ``(T, H, W', 3)`` uint8 each."""
    from .viz.overlay import draw_track
    from .viz.skeleton3d import turntable_video

    return {"overlay": draw_track(frames, result.track),
            "turntable": turntable_video(frames[result.frames], level_joints(result.reconstruction))}


def render_keypoint_views(frames: np.ndarray, points2d: np.ndarray, confidence: np.ndarray,
                          joints3d: np.ndarray, labels=None) -> dict[str, np.ndarray]:
    """The overlay (the 2D points over the frames) and turntable videos of a lift of a
    detector's points: ``frames (T, H, W, 3)`` uint8 RGB, ``points2d (T, J, 2)`` pixels,
    ``confidence (T, J)``, ``joints3d (T, J, 3)`` metres; ``labels (T,)`` the frame numbers
    shown (default ``0 .. T - 1``). Returns ``(T, H, W', 3)`` uint8 each."""
    from .viz.overlay import draw_track_frame
    from .viz.skeleton3d import turntable_video

    labels = range(len(frames)) if labels is None else labels
    overlay = np.stack([draw_track_frame(f, p, c, label=f"frame {t}")
                        for t, f, p, c in zip(labels, frames, points2d, confidence)])
    return {"overlay": overlay, "turntable": turntable_video(frames, np.asarray(joints3d, dtype=np.float64))}


def write_outputs(out: str | Path, result, frames: np.ndarray, fps: float, views: bool = True,
                  rendered: dict[str, np.ndarray] | None = None) -> dict[str, Path]:
    """Write every output of a :class:`~motionprior.pipeline.VideoReconstruction`.

    Args:
        out: folder (created).
        result: the video reconstruction.
        frames: ``(T_video, H, W, 3)`` uint8 RGB frames of the video.
        fps: frame rate of the videos written.
        views: also write the overlay and turntable videos and the summary plot.
        rendered: :func:`render_views` of ``result``, when the caller made them already.

    Returns:
        ``{name: path}`` of the files written.
    """
    from .viz.skeleton3d import save_figure, summary_figure

    out = make_output_folder(out)
    tr, d = result.track, result.diagnostics
    raw = np.asarray(result.joints3d, dtype=np.float64)
    if views:
        rendered = rendered or render_views(result, frames)
        fig = summary_figure(level_joints(result.reconstruction), np.asarray(result.joint_std), tr.points,
                             tr.confidence, fps)
        plan = floor_plan(result.reconstruction, fps)
    paths = {"track_npz": tr.save(out / "track.npz"), "track_json": tr.save(out / "track.json")}
    paths.update(write_motion(out, result.reconstruction, fps, raw, result.joint_std, result.frames,
                              confidence=d.confidence, reprojection_px=d.reprojection_px,
                              joint_std_mm=d.joint_std_mm, inlier=d.inlier))
    if views:
        from .io.video import write_video

        paths["overlay"] = write_video(out / "overlay.mp4", rendered["overlay"], fps)
        paths["turntable"] = write_video(out / "turntable.mp4", rendered["turntable"], fps)
        save_figure(fig, out / "summary.png")
        paths["summary"] = out / "summary.png"
        save_figure(plan, out / "floor_plan.png")
        paths["floor_plan"] = out / "floor_plan.png"
        paths["preview"] = write_preview(out / "preview.jpg", rendered["overlay"], rendered["turntable"])
    return paths


def write_motion(out: Path, res, fps: float, joints3d=None, joint_std=None, frames=None,
                 **diagnostics: np.ndarray) -> dict[str, Path]:
    """Write a reconstruction's ``motion3d.npz``, ``motion3d.json`` and ``motion.bvh`` to the
    folder ``out``, each atomically.

    Args:
        res: the :class:`~motionprior.reconstruct.Reconstruction`.
        fps: the frame rate written to the files.
        joints3d: ``(T, J, 3)`` metres, camera frame (default ``res.joints3d``); joint_std
            ``(T, J)`` metres (default ``res.joint_std``); frames ``(T,)`` the frame of every
            row (default ``0 .. T - 1``).
        diagnostics: more ``(T,)`` arrays for the ``.npz`` (per-frame confidence, ...).

    Returns:
        ``{"motion_npz", "motion_json", "bvh"}`` paths.
    """
    from .io.bvh_export import rigid_joints, write_bvh

    raw = np.asarray(res.joints3d if joints3d is None else joints3d, dtype=np.float64)
    std = np.asarray(res.joint_std if joint_std is None else joint_std, dtype=np.float32)
    frames = np.arange(len(raw)) if frames is None else np.asarray(frames)
    rigid = rigid_joints(raw)  # bone lengths do not depend on the frame
    camera = fitted_camera(res)
    world = camera.to_world(rigid).numpy()
    arrays = dict(joints3d=rigid.astype(np.float32), joints3d_raw=raw.astype(np.float32), joint_std=std,
                  joints_world=world.astype(np.float32), frames=frames,
                  theta=res.theta.numpy(), scale=res.scale.numpy(), translation=res.translation.numpy(),
                  window_starts=res.window_starts.numpy(), component=res.component.numpy(),
                  snippet_log_posterior=res.snippet_log_posterior.numpy(), **diagnostics,
                  fps=np.array(fps), joint_names=np.array(JOINT_NAMES),
                  camera_rotation=camera.rotation.numpy(), camera_translation=camera.translation.numpy(),
                  camera_focal=np.array(camera.focal), camera_pitch=np.array(camera.pitch),
                  camera_roll=np.array(camera.roll), camera_height=np.array(camera.height))
    doc = {"joint_names": list(JOINT_NAMES), "units": "metres", "frame": "camera: x right, y down, z away",
           "world": "Y up, ground at y = 0 (pinhole), the camera at (0, height, 0) looking along -Z; "
                    "world = R^T (camera - t) with R, t the camera's rotation and translation",
           "camera": camera.as_dict(), "fps": fps, "frames": [{"frame": int(f), "joints3d": np.round(j, 5).tolist(),
                                   "std": np.round(s, 5).tolist()} for f, j, s in zip(frames, rigid, std)]}
    paths = {"motion_npz": atomic_write(out / "motion3d.npz", lambda t: np.savez_compressed(t, **arrays), suffix=".npz"),
             "motion_json": atomic_write_json(out / "motion3d.json", doc)}
    write_bvh(out / "motion.bvh", world, fps)
    paths["bvh"] = out / "motion.bvh"
    return paths


def write_preview(path: Path, overlay: np.ndarray, turntable: np.ndarray) -> Path:
    """A JPEG of two moments (a quarter and three quarters in): the overlay frame beside the
    3D panel of the turntable video. ``overlay (T, H, W, 3)``, ``turntable (T, H, W + W3, 3)``."""
    import cv2

    W = overlay.shape[2]
    rows = [np.concatenate([overlay[i], turntable[i][:, W:]], 1)
            for i in sorted({len(overlay) // 4, (3 * len(overlay)) // 4})]
    img = cv2.cvtColor(np.concatenate(rows, 0), cv2.COLOR_RGB2BGR)

    def save(tmp: str) -> None:
        if not cv2.imwrite(tmp, img, [cv2.IMWRITE_JPEG_QUALITY, 90]):
            raise MotionPriorError(f"could not write {path}")

    return atomic_write(path, save, suffix=".jpg")
