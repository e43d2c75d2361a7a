"""The real-camera protocol: held-out motion seen as users film people, with a detector's errors.

Each case is one clip of a held-out motion and one random static pinhole camera in a
1920 x 1080 image:

* the lens 0.5-2.5 m above the ground, 2-8 m from the person (horizontally, from the clip's
  mean pelvis), pitched -10 to 35 degrees (positive looking down) and rolled +-10 degrees;
* a focal length from a phone's main camera (26 mm equivalent, a 69 degree horizontal field of
  view) to a short tele (85 mm, 24 degrees), log-uniform, with the body 300-700 px tall: the
  distance follows from the two and cases outside 2-8 m are drawn again;
* the person anywhere in the middle half of the frame, the principal point up to 8 px off the
  image centre, and every joint in front of the lens and in the image.

Variants (:data:`REAL_VARIANTS`):

* ``p_clean``: the projected joints as they are;
* ``p_detector``: a detector's errors: jitter of 1 % of the body's height in the image (std
  per coordinate), 10 % of the points missing in runs, 1 % wild points anywhere in the body's
  box grown by half its size;
* ``p_swaps``: ``p_detector`` after left/right label swaps: the arms' and the legs' labels
  exchanged in short runs (2-8 frames, about one run of each per two seconds), and in half the
  clips the whole body's labels for 10-30 frames (the detector took the back for the front).

Units: metres, pixels, radians; the truth is given in the camera frame (x right, y down,
z away, absolute depth) and in the world (Y up, the mocap's floor at y = 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import torch

from ..camera.orthographic import world_to_camera
from ..camera.pinhole import focal_from_fov, perspective_project
from ..errors import MotionPriorError
from ..motion import Motion
from ..skeleton import JOINT_INDEX, LR_SWAP, NUM_JOINTS
from .orthographic import missing_runs

#: Variant name -> (detector errors, label swaps).
REAL_VARIANTS: dict[str, tuple[bool, bool]] = {
    "p_clean": (False, False),
    "p_detector": (True, False),
    "p_swaps": (True, True),
}

IMAGE_SIZE = (1920, 1080)
#: Horizontal fields of view (degrees) of a phone's main camera and of a short tele.
FOV_RANGE = (69.4, 23.9)
DISTANCE_RANGE = (2.0, 8.0)
HEIGHT_RANGE = (0.5, 2.5)
PITCH_RANGE = (math.radians(-10.0), math.radians(35.0))
MAX_ROLL = math.radians(10.0)
BODY_PX_RANGE = (300.0, 700.0)
MAX_CENTER_OFFSET = 8.0

_ARMS = [JOINT_INDEX[f"{s}_{n}"] for s in ("l", "r") for n in ("shoulder", "elbow", "wrist", "hand")]
_LEGS = [JOINT_INDEX[f"{s}_{n}"] for s in ("l", "r") for n in ("hip", "knee", "ankle", "toe")]
#: Swap labels of :attr:`CameraCase.swaps`: what was exchanged in a frame.
SWAP_NONE, SWAP_ARMS, SWAP_LEGS, SWAP_LIMBS, SWAP_BODY = 0, 1, 2, 3, 4


@dataclass(frozen=True)
class CameraSpec:
    """A static pinhole camera of a case.

    Attributes:
        focal: pixels; center: ``(c_u, c_v)`` pixels; image_size: ``(W, H)``.
        pitch, roll: radians (pitch positive looking down); yaw: the heading, radians.
        position: ``(3,)`` the lens in the world, metres (its ``y`` is the height above the floor).
    """

    focal: float
    center: tuple[float, float]
    image_size: tuple[int, int]
    pitch: float
    roll: float
    yaw: float
    position: tuple[float, float, float]

    @property
    def height(self) -> float:
        return float(self.position[1])

    def rotation(self) -> torch.Tensor:
        """``(3, 3)`` float64: world vectors -> camera vectors."""
        return world_to_camera(torch.tensor(self.yaw, dtype=torch.float64), self.pitch, self.roll)

    def to_camera(self, world: torch.Tensor) -> torch.Tensor:
        """World points ``(..., 3)`` -> camera frame, metres."""
        c = torch.tensor(self.position, dtype=torch.float64)
        return (world.to(torch.float64) - c) @ self.rotation().T

    def up(self) -> torch.Tensor:
        """``(3,)``: the world's up in camera coordinates."""
        return self.rotation()[:, 1]


@dataclass(frozen=True)
class CameraCase:
    """One clip seen by one camera.

    Attributes:
        name: motion name, clip and variant.
        points2d: ``(T, J, 2)`` pixels, NaN where missing (may lie outside the image with wild points).
        truth: ``(T, J, 3)`` metres, camera frame, absolute depth.
        world: ``(T, J, 3)`` metres, world frame (Y up, floor at 0).
        camera: the :class:`CameraSpec`.
        subject_height: the person's standing height, metres
            (:func:`~motionprior.reconstruct.perspective.standing_height` of the truth).
        fps: frames per second.
        swaps: ``(T,)`` int, the label swap of every frame (``SWAP_*``).
        wild: ``(T, J)`` bool, the points replaced by wild points.
    """

    name: str
    points2d: torch.Tensor
    truth: torch.Tensor
    world: torch.Tensor
    camera: CameraSpec
    subject_height: float
    fps: float
    swaps: torch.Tensor
    wild: torch.Tensor


def _in_view(uv: torch.Tensor, cam: torch.Tensor, size) -> float:
    """Share of points in front of the lens (0.5 m) and inside the image."""
    W, H = size
    ok = (cam[..., 2] > 0.5) & (uv[..., 0] >= 0) & (uv[..., 0] < W) & (uv[..., 1] >= 0) & (uv[..., 1] < H)
    return float(ok.double().mean())


def sample_camera(world: torch.Tensor, rng: np.random.Generator, image_size=IMAGE_SIZE,
                  tries: int = 400, strict: bool = True) -> CameraSpec:
    """A camera of the protocol (module docstring) that keeps ``world (T, J, 3)`` in view.

    Args:
        strict: refuse a clip that no camera keeps at least 90 % in view; ``False`` returns
            the camera that keeps most of it (for training clips).

    Raises:
        MotionPriorError: when no camera of the protocol keeps the clip in view (a motion that
            travels further than the widest view at 8 m).
    """
    from ..reconstruct.perspective import standing_height

    W, H = image_size
    body = standing_height(world)
    pelvis = world[:, JOINT_INDEX["pelvis"]].mean(0).to(torch.float64)
    f_lo, f_hi = (focal_from_fov(v, image_size) for v in FOV_RANGE)
    best, best_share = None, -1.0
    for _ in range(tries):
        f = math.exp(rng.uniform(math.log(f_lo), math.log(f_hi)))
        d = f * body / rng.uniform(*BODY_PX_RANGE)
        if not DISTANCE_RANGE[0] <= d <= DISTANCE_RANGE[1]:
            continue
        pitch = rng.uniform(*PITCH_RANGE)
        below = rng.uniform(-1.0, 1.0) * math.atan(0.25 * H / f)   # the body's angle below the axis
        height = float(pelvis[1]) + d * math.tan(pitch + below)
        if not HEIGHT_RANGE[0] <= height <= HEIGHT_RANGE[1]:
            continue
        heading = rng.uniform(0.0, 2.0 * math.pi)
        look = torch.tensor([math.sin(heading), 0.0, -math.cos(heading)], dtype=torch.float64)
        position = pelvis - d * look
        position[1] = height
        pan = rng.uniform(-1.0, 1.0) * math.atan(0.25 * W / f)
        center = (W / 2 + rng.uniform(-MAX_CENTER_OFFSET, MAX_CENTER_OFFSET),
                  H / 2 + rng.uniform(-MAX_CENTER_OFFSET, MAX_CENTER_OFFSET))
        spec = CameraSpec(float(f), center, tuple(image_size), float(pitch), float(rng.uniform(-MAX_ROLL, MAX_ROLL)),
                          float(heading + pan), tuple(float(v) for v in position))
        cam = spec.to_camera(world)
        share = _in_view(perspective_project(cam, spec.focal, spec.center), cam, image_size)
        if share == 1.0:
            return spec
        if share > best_share:
            best, best_share = spec, share
    if best is None or (strict and best_share < 0.9):
        raise MotionPriorError(f"no camera of the real-camera protocol keeps this clip in view "
                               f"(best {100 * max(best_share, 0):.0f} % of its points)")
    return best


def swap_labels(points: torch.Tensor, rng: np.random.Generator, whole_body: bool, fps: float = 30.0):
    """Left/right label swaps of ``points (T, J, 2)``: arm and leg runs, and (``whole_body``)
    one run of the whole body's labels. Returns ``(points, swaps (T,) int)``."""
    T = points.shape[0]
    labels = np.zeros(T, dtype=np.int64)
    for bit in (SWAP_ARMS, SWAP_LEGS):
        for _ in range(rng.poisson(T / (2.0 * fps))):
            n = int(rng.integers(2, 9))
            s = int(rng.integers(0, max(1, T - n + 1)))
            labels[s:s + n] |= bit
    if whole_body and T > 10:
        n = int(rng.integers(10, min(30, T) + 1))
        s = int(rng.integers(0, T - n + 1))
        labels[s:s + n] = SWAP_BODY
    out = points.clone()
    swap = torch.as_tensor(LR_SWAP)
    for t in np.nonzero(labels)[0]:
        lab = labels[t]
        if lab == SWAP_BODY:
            out[t] = points[t, swap]
            continue
        for bit, idx in ((SWAP_ARMS, _ARMS), (SWAP_LEGS, _LEGS)):
            if lab & bit:
                out[t, idx] = points[t, swap[idx]]
    return out, torch.as_tensor(labels)


def detector_errors(points: torch.Tensor, rng: np.random.Generator, jitter: float = 0.01, missing: float = 0.10,
                    wild: float = 0.01) -> tuple[torch.Tensor, torch.Tensor]:
    """A detector's errors on ``points (T, J, 2)`` pixels (module docstring). Returns
    ``(points with NaN where missing, wild (T, J) bool)``."""
    T, J, _ = points.shape
    v = points[..., 1]
    body_px = float((v.amax(1) - v.amin(1)).median())
    out = points + torch.as_tensor(rng.normal(scale=jitter * body_px, size=points.shape))
    lo, hi = points.reshape(-1, 2).amin(0), points.reshape(-1, 2).amax(0)
    pad = 0.5 * (hi - lo)
    is_wild = torch.as_tensor(rng.random((T, J)) < wild)
    fake = torch.as_tensor(rng.uniform(0, 1, size=(T, J, 2))) * (hi - lo + 2 * pad) + (lo - pad)
    out = torch.where(is_wild[..., None], fake, out)
    gone = torch.as_tensor(missing_runs(T, J, missing, rng)) & ~is_wild
    out[gone] = float("nan")
    return out, is_wild


def render_camera_case(motion: Motion, variant: str, rng: np.random.Generator, image_size=IMAGE_SIZE,
                       name: str | None = None) -> CameraCase:
    """Film ``motion`` with a random camera of the protocol and corrupt the 2D as ``variant`` says.

    Example:
        >>> import numpy as np
        >>> from motionprior.synth import generate_motion
        >>> m = generate_motion("walk", num_frames=60, rng=np.random.default_rng(0))
        >>> case = render_camera_case(m, "p_detector", np.random.default_rng(1))
        >>> case.points2d.shape, bool((case.truth[..., 2] > 0).all())
        (torch.Size([60, 20, 2]), True)
    """
    from ..reconstruct.perspective import standing_height

    if variant not in REAL_VARIANTS:
        raise MotionPriorError(f"unknown real-camera variant {variant!r}; expected one of {list(REAL_VARIANTS)}")
    noisy, swapped = REAL_VARIANTS[variant]
    world = torch.as_tensor(motion.joints, dtype=torch.float64)
    if world.dim() != 3 or world.shape[1:] != (NUM_JOINTS, 3):
        raise MotionPriorError(f"motion joints must be (T, {NUM_JOINTS}, 3); got {tuple(world.shape)}")
    spec = sample_camera(world, rng, image_size)
    cam = spec.to_camera(world)
    uv = perspective_project(cam, spec.focal, spec.center)
    T = world.shape[0]
    labels = torch.zeros(T, dtype=torch.long)
    if swapped:
        uv, labels = swap_labels(uv, rng, whole_body=bool(rng.random() < 0.5), fps=motion.fps)
    wild = torch.zeros(T, NUM_JOINTS, dtype=torch.bool)
    if noisy:
        uv, wild = detector_errors(uv, rng)
    return CameraCase(f"{name or motion.name}/{variant}", uv, cam, world, spec, standing_height(world),
                      float(motion.fps), labels, wild)


def clips(motions: list[Motion], frames: int, min_frames: int = 30) -> list[Motion]:
    """The motions cut into consecutive clips of ``frames`` frames (a last piece shorter than
    ``min_frames`` is dropped), named ``<motion>@<first frame>``."""
    out = []
    for m in motions:
        for s in range(0, m.num_frames, frames):
            piece = m.slice(s, min(m.num_frames, s + frames))
            if piece.num_frames >= min_frames:
                out.append(replace(piece, name=f"{m.name}@{s}"))
    return out


def training_renderer(variant: str = "p_detector", image_size=IMAGE_SIZE):
    """A :data:`~motionprior.baselines.tcn_lifter.Renderer` of this protocol for training the
    learned baselines: each clip filmed by a random camera of the protocol with the 2D errors of
    ``variant`` (``p_swaps``: the swaps too), so that a baseline sees what the method sees.

    Example:
        >>> import numpy as np, torch
        >>> from motionprior.synth import generate_motion
        >>> m = generate_motion("walk", num_frames=40, rng=np.random.default_rng(0))
        >>> uv, cam, size = training_renderer()(torch.as_tensor(m.joints), np.random.default_rng(0))
        >>> uv.shape, cam.shape, size
        (torch.Size([40, 20, 2]), torch.Size([40, 20, 3]), (1920, 1080))
    """
    if variant not in REAL_VARIANTS:
        raise MotionPriorError(f"unknown real-camera variant {variant!r}; expected one of {list(REAL_VARIANTS)}")
    noisy, swapped = REAL_VARIANTS[variant]

    def render(world: torch.Tensor, rng: np.random.Generator):
        world = world.to(torch.float64)
        spec = sample_camera(world, rng, image_size, tries=100, strict=False)
        cam = spec.to_camera(world)
        uv = perspective_project(cam, spec.focal, spec.center)
        if swapped:
            uv, _ = swap_labels(uv, rng, whole_body=bool(rng.random() < 0.5))
        if noisy:
            uv, _ = detector_errors(uv, rng)
        return uv, cam, tuple(image_size)

    return render


@dataclass(frozen=True)
class RealPrediction:
    """What a method returns for one :class:`CameraCase`, all ``(T, J, 3)`` metres in the camera
    frame with absolute depth.

    Attributes:
        joints: with nothing known of the camera but the image size (the default use).
        known_focal: told the focal length (``None``: the method takes none).
        known_height: told the focal length and the person's height (``None``: as ``known_focal``).
        pitch, roll, focal: the camera the method estimated (``None``: it estimates none).
    """

    joints: torch.Tensor
    known_focal: torch.Tensor | None = None
    known_height: torch.Tensor | None = None
    pitch: float | None = None
    roll: float | None = None
    focal: float | None = None


@dataclass(frozen=True)
class RealScores:
    """One method on one variant: errors in mm (means over cases), RTE and focal error in %,
    jitter in m/s^3, foot sliding in mm per frame, angles in degrees (medians over cases)."""

    p_mpjpe: float
    p_mpjpe_known_focal: float
    n_mpjpe: float
    mpjpe_known: float
    wa_mpjpe: float
    w_mpjpe: float
    rte: float
    jitter: float
    foot_sliding: float
    pitch_error: float
    roll_error: float
    up_error: float
    focal_error: float
    bone_ratio: float
    fps: float

    HEADER = ("P-MPJPE", "P-MPJPE known f", "N-MPJPE", "MPJPE known f+h", "WA-MPJPE", "W-MPJPE", "RTE %",
              "jitter m/s³", "foot slide mm", "pitch err °", "roll err °", "up err °", "focal err %", "bone ratio",
              "fps")

    def row(self) -> tuple[str, ...]:
        f = lambda v, fmt: "–" if v != v else format(v, fmt)
        return (f(self.p_mpjpe, ".1f"), f(self.p_mpjpe_known_focal, ".1f"), f(self.n_mpjpe, ".1f"),
                f(self.mpjpe_known, ".1f"), f(self.wa_mpjpe, ".1f"), f(self.w_mpjpe, ".1f"), f(self.rte, ".1f"),
                f(self.jitter, ".1f"), f(self.foot_sliding, ".1f"), f(self.pitch_error, ".1f"),
                f(self.roll_error, ".1f"), f(self.up_error, ".1f"), f(self.focal_error, ".1f"),
                f(self.bone_ratio, ".3f"), f(self.fps, ".0f"))


def _up(pitch: float, roll: float) -> torch.Tensor:
    return world_to_camera(torch.zeros((), dtype=torch.float64), pitch, roll)[:, 1]


def score_real(preds: list[RealPrediction], cases: list[CameraCase], seconds: float) -> RealScores:
    """Average the metrics over the cases (module docstring of :mod:`motionprior.metrics` for
    the world-frame ones; ``seconds`` the time the default predictions took)."""
    from .. import metrics

    nan = float("nan")
    acc: dict[str, list[float]] = {k: [] for k in ("p", "pf", "n", "mk", "wa", "w", "rte", "jit", "fs", "dp",
                                                   "dr", "du", "df", "bone")}
    frames = 0
    for pred, case in zip(preds, cases):
        t = case.truth
        j = pred.joints.to(torch.float64)
        frames += t.shape[0]
        acc["p"].append(float(metrics.p_mpjpe(j, t)))
        acc["n"].append(float(metrics.n_mpjpe(j, t)))
        acc["wa"].append(float(metrics.wa_mpjpe(j, t)))
        acc["w"].append(float(metrics.w_mpjpe(j, t)))
        acc["rte"].append(float(metrics.root_translation_error(j, t)))
        acc["jit"].append(float(metrics.jitter(j, case.fps)))
        acc["fs"].append(float(metrics.foot_sliding(j, t)))
        acc["bone"].append(float(metrics.bone_length_ratio(j, t)))
        kf = pred.known_focal if pred.known_focal is not None else pred.joints
        acc["pf"].append(float(metrics.p_mpjpe(kf.to(torch.float64), t)))
        kh = pred.known_height if pred.known_height is not None else kf
        acc["mk"].append(float(metrics.mpjpe(kh.to(torch.float64), t)))
        if pred.pitch is not None and pred.roll is not None:
            acc["dp"].append(abs(math.degrees(pred.pitch - case.camera.pitch)))
            acc["dr"].append(abs(math.degrees(pred.roll - case.camera.roll)))
            cos = float((_up(pred.pitch, pred.roll) @ case.camera.up()).clamp(-1, 1))
            acc["du"].append(math.degrees(math.acos(cos)))
        if pred.focal is not None:
            acc["df"].append(100.0 * abs(pred.focal / case.camera.focal - 1.0))
    mean = lambda k, scale=1.0: scale * float(np.mean(acc[k])) if acc[k] else nan
    median = lambda k: float(np.median(acc[k])) if acc[k] else nan
    return RealScores(mean("p", 1000), mean("pf", 1000), mean("n", 1000), mean("mk", 1000), mean("wa", 1000),
                      mean("w", 1000), mean("rte", 100), mean("jit"), mean("fs", 1000), median("dp"), median("dr"),
                      median("du"), median("df"), mean("bone"), frames / max(seconds, 1e-9))


def markdown_table_real(results: dict[str, dict[str, RealScores]]) -> str:
    """``results[variant][method]`` as one markdown table."""
    lines = ["| variant | method | " + " | ".join(RealScores.HEADER) + " |",
             "|---|---|" + "---|" * len(RealScores.HEADER)]
    for variant, methods in results.items():
        for method, s in methods.items():
            lines.append(f"| {variant} | {method} | " + " | ".join(s.row()) + " |")
    return "\n".join(lines)
