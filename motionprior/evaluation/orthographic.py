"""Held-out evaluation cases for lifting: motions rendered at random cameras, with the
corruptions of issue 3's variants (clean, noise, missing runs, outliers, all three)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from ..camera import project, to_camera
from ..errors import MotionPriorError
from ..motion import Motion

#: Variant name -> (noise px, missing share, outlier share).
VARIANTS: dict[str, tuple[float, float, float]] = {
    "a_clean": (0.0, 0.0, 0.0),
    "b_noise2px": (2.0, 0.0, 0.0),
    "c_missing20": (0.0, 0.20, 0.0),
    "d_outliers5": (0.0, 0.0, 0.05),
    "e_all": (2.0, 0.20, 0.05),
}


@dataclass(frozen=True)
class Case:
    """One rendered motion.

    Attributes:
        name: motion name and variant.
        points2d: ``(T, J, 2)`` pixels, NaN where missing.
        truth: ``(T, J, 3)`` metres, camera frame (x right, y down, z away), no translation.
        theta: camera yaw, radians; scale: pixels per metre; offset: ``(2,)`` pixels.
        outliers: ``(T, J)`` bool, points replaced by outliers.
        fps: frames per second; contacts: ``(T, 2)`` true foot contacts or ``None``.
    """

    name: str
    points2d: torch.Tensor
    truth: torch.Tensor
    theta: float
    scale: float
    offset: torch.Tensor
    outliers: torch.Tensor
    fps: float
    contacts: torch.Tensor | None = None


def missing_runs(T: int, J: int, share: float, rng: np.random.Generator, mean_run: int = 8) -> np.ndarray:
    """``(T, J)`` bool mask with about ``share`` of points missing in runs of frames per joint."""
    mask = np.zeros((T, J), bool)
    target = int(round(share * T * J))
    while mask.sum() < target:
        j = rng.integers(J)
        length = max(1, int(rng.exponential(mean_run)))
        start = rng.integers(0, max(1, T - length + 1))
        mask[start : start + length, j] = True
    return mask


def render_case(motion: Motion, variant: str, rng: np.random.Generator, *, scale_range=(100.0, 300.0),
                image_size=(640, 480)) -> Case:
    """Render ``motion`` with a random yaw in [0, 2 pi), scale and translation, then corrupt it.

    Outliers are points moved uniformly within the 2D body box enlarged by half its size.
    """
    if variant not in VARIANTS:
        raise MotionPriorError(f"unknown variant {variant!r}; expected one of {list(VARIANTS)}")
    noise, miss, outl = VARIANTS[variant]
    X = torch.as_tensor(motion.joints, dtype=torch.float64)
    T, J, _ = X.shape
    theta = float(rng.uniform(0.0, 2.0 * math.pi))
    scale = float(rng.uniform(*scale_range))
    th = torch.tensor(theta, dtype=torch.float64)
    centred = X - X[:, :1].mean(0, keepdim=True) * torch.tensor([1.0, 0.0, 1.0], dtype=torch.float64)
    offset = torch.tensor([image_size[0] / 2 + rng.uniform(-50, 50), image_size[1] / 2 + rng.uniform(-50, 50)],
                          dtype=torch.float64)
    pts = project(centred, th, torch.tensor(scale, dtype=torch.float64), offset)
    if noise:
        pts = pts + torch.as_tensor(rng.normal(scale=noise, size=pts.shape))
    outliers = np.zeros((T, J), bool)
    if outl:
        outliers = rng.random((T, J)) < outl
        lo, hi = pts.reshape(-1, 2).amin(0), pts.reshape(-1, 2).amax(0)
        pad = 0.5 * (hi - lo)
        fake = torch.as_tensor(rng.uniform(0, 1, size=(T, J, 2))) * (hi - lo + 2 * pad) + (lo - pad)
        pts = torch.where(torch.as_tensor(outliers)[..., None], fake, pts)
    if miss:
        gone = missing_runs(T, J, miss, rng) & ~outliers
        pts[torch.as_tensor(gone)] = float("nan")
    contacts = motion.meta.get("contacts")
    return Case(f"{motion.name}/{variant}", pts, to_camera(centred, th), theta, scale, offset,
                torch.as_tensor(outliers), motion.fps,
                None if contacts is None else torch.as_tensor(np.asarray(contacts)[:T], dtype=torch.bool))


@dataclass(frozen=True)
class Scores:
    """Errors of one method on one variant, averaged over the cases (mm, mm/s^2, m/s, share)."""

    mpjpe: float
    n_mpjpe: float
    p_mpjpe: float
    rigid: float
    accel: float
    skating: float
    bone_std: float
    flips: float
    fps: float
    coverage: float = float("nan")

    HEADER = ("MPJPE", "N-MPJPE", "P-MPJPE", "rigid", "accel mm/s²", "skate m/s", "bone sd", "flips %",
              "in 2σ %", "fps")

    def row(self) -> tuple[str, ...]:
        return (f"{self.mpjpe:.1f}", f"{self.n_mpjpe:.1f}", f"{self.p_mpjpe:.1f}", f"{self.rigid:.1f}",
                f"{self.accel:.1f}", f"{self.skating:.3f}", f"{self.bone_std:.1f}", f"{100 * self.flips:.1f}",
                "–" if self.coverage != self.coverage else f"{100 * self.coverage:.1f}", f"{self.fps:.0f}")


def score(preds: list, cases: list[Case], seconds: float) -> Scores:
    """Average the metrics of :mod:`motionprior.metrics` over cases (metres in, mm out).

    ``preds`` holds ``(T, J, 3)`` joints per case, or ``(joints, std)`` pairs from a method that
    predicts its uncertainty (``std`` ``(T, J)``), which adds the 2-sigma coverage.
    """
    from .. import metrics
    from ..reconstruct.contact import detect_contacts

    acc: dict[str, list[float]] = {k: [] for k in ("mpjpe", "n", "p", "rigid", "accel", "skate", "bone", "flip",
                                                   "cover")}
    frames = 0
    for pred, case in zip(preds, cases):
        if isinstance(pred, tuple):
            pred, std = pred
            acc["cover"].append(float(metrics.uncertainty_coverage(pred, case.truth, std)))
        pred = pred.to(torch.float64)
        t = case.truth
        frames += t.shape[0]
        acc["mpjpe"].append(float(metrics.mpjpe(pred, t)))
        acc["n"].append(float(metrics.n_mpjpe(pred, t)))
        acc["p"].append(float(metrics.p_mpjpe(pred, t)))
        acc["rigid"].append(float(metrics.rigid_sequence_error(pred, t)))
        acc["accel"].append(float(metrics.acceleration_error(pred, t, case.fps)))
        contacts = case.contacts if case.contacts is not None else detect_contacts(t, case.fps)
        # skating in the camera frame: horizontal = orthogonal to camera y (level camera)
        acc["skate"].append(float(metrics.foot_skating(pred, contacts, case.fps, up=1)))
        acc["bone"].append(float(metrics.bone_length_std(pred)))
        acc["flip"].append(float(metrics.flip_share(pred, t)))
    mean = {k: float(np.mean(v)) if v else float("nan") for k, v in acc.items()}
    return Scores(1000 * mean["mpjpe"], 1000 * mean["n"], 1000 * mean["p"], 1000 * mean["rigid"],
                  1000 * mean["accel"], mean["skate"], 1000 * mean["bone"], mean["flip"],
                  frames / max(seconds, 1e-9), mean["cover"])


def markdown_table(results: dict[str, dict[str, Scores]]) -> str:
    """``results[variant][method]`` as one markdown table."""
    lines = ["| variant | method | " + " | ".join(Scores.HEADER) + " |",
             "|---|---|" + "---|" * len(Scores.HEADER)]
    for variant, methods in results.items():
        for method, s in methods.items():
            lines.append(f"| {variant} | {method} | " + " | ".join(s.row()) + " |")
    return "\n".join(lines)
