"""A Martinez et al. (2017) "simple yet effective baseline" 2D-to-3D lifter, per frame.

Architecture: ``Linear(3J -> width)``-BatchNorm-ReLU-Dropout, then ``num_blocks`` residual
blocks of (Linear-BatchNorm-ReLU-Dropout) x 2, then ``Linear(width -> 3J)``; ``width = 1024``
and two blocks as in the paper (dropout 0.2 rather than 0.5: it converges better in the short
CPU runs this package makes). Loss: mean per-joint Euclidean error; Adam, exponential learning
rate decay from 1e-3 to 1e-4.

Input of one frame (``J = 20`` joints, 3 numbers each):

* the 2D points divided by the sequence's estimated image scale
  (:func:`~motionprior.baselines.flat.estimate_scale`, with the training motions' mean segment
  lengths as the reference), so that the units are "metres of a reference-size body";
* root-centred: minus the pelvis, or, when the pelvis is missing, minus the mid-hip, or the mean
  of the visible points;
* **missing points**: coordinates set to 0 and a visibility channel (1 seen, 0 missing). During
  training points are dropped at random (per clip a drop rate drawn up to ``max_missing``), so the
  network learns to impute the missing joints from the others;
* standardised by the per-dimension mean and standard deviation of the training inputs.

Output: the 3D joints relative to the pelvis in the camera frame (x right, y down, z away), in
the same units as the input (the true 3D times ``true scale / estimated scale``, so that the
output's x, y match the input 2D). :meth:`MLPLifter.lift` then translates every frame so that
its x, y fit the visible 2D points (least squares) and puts the pelvis at depth ``z = 0``; a
frame with no visible point is interpolated in time from its neighbours. With
``observed_xy=True`` the visible points keep their observed x, y (exact under an orthographic
camera) and the network supplies only depth and the missing points.

Training data: the training motions cut into clips, each rendered with
:func:`motionprior.camera.project` from a random camera: yaw uniform in 0-360°, mild pitch and
roll, a random scale and image offset; then Gaussian 2D noise and random missing points.
Every epoch draws new cameras.

Example:
    >>> import math, torch
    >>> from motionprior.synth import generate_dataset
    >>> from motionprior.camera import project
    >>> motions = generate_dataset(2, 2, num_frames=40, seed=0)
    >>> lifter = train_mlp_lifter(motions, epochs=1, width=64, seed=0)
    >>> uv = project(torch.as_tensor(motions[0].joints), torch.tensor(1.0), torch.tensor(150.0),
    ...              torch.tensor([300.0, 200.0]))
    >>> lifter.lift(uv).shape
    torch.Size([40, 20, 3])
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import torch
from torch import nn

from ..atomic import atomic_write
from ..camera import project, to_camera
from ..errors import CheckpointError, MotionPriorError
from ..motion import Motion
from ..skeleton import JOINT_INDEX, NUM_JOINTS
from .flat import (DEFAULT_BONE_LENGTHS, check_points2d, estimate_scale_batch, interpolate_time,
                   reference_lengths)

__all__ = ["FORMAT", "FORMAT_VERSION", "MLPLifter", "MLPTrainConfig", "lift_features",
           "train_mlp_lifter"]

FORMAT = "motionprior.mlp_lifter"
FORMAT_VERSION = 1
_PELVIS = JOINT_INDEX["pelvis"]
_HIPS = [JOINT_INDEX["l_hip"], JOINT_INDEX["r_hip"]]


def lift_features(norm2d: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Root-centred, zero-filled 2D with a visibility channel.

    Args:
        norm2d: ``(..., J, 2)`` scale-normalised 2D points (NaN = missing).

    Returns:
        ``(features, root)``: ``(..., J, 3)`` (x, y, visible) and the ``(..., 2)`` root that was
        subtracted (pelvis, else mid-hip, else mean of the visible points; 0 if none).
    """
    seen = ~torch.isnan(norm2d[..., 0])
    filled = torch.nan_to_num(norm2d, nan=0.0)
    w = seen.to(norm2d.dtype)[..., None]
    mean_all = (filled * w).sum(-2) / w.sum(-2).clamp_min(1.0)
    hips_w = w[..., _HIPS, :]
    mid_hip = (filled[..., _HIPS, :] * hips_w).sum(-2) / hips_w.sum(-2).clamp_min(1.0)
    root = torch.where(seen[..., _HIPS].any(-1, keepdim=True), mid_hip, mean_all)
    root = torch.where(seen[..., _PELVIS : _PELVIS + 1], filled[..., _PELVIS, :], root)
    xy = (filled - root[..., None, :]) * w
    return torch.cat([xy, w], -1), root


class _Block(nn.Module):
    """Residual block: (Linear-BatchNorm-ReLU-Dropout) x 2 plus the input."""

    def __init__(self, width: int, dropout: float):
        super().__init__()
        self.net = nn.Sequential(
            nn.Linear(width, width), nn.BatchNorm1d(width), nn.ReLU(), nn.Dropout(dropout),
            nn.Linear(width, width), nn.BatchNorm1d(width), nn.ReLU(), nn.Dropout(dropout),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.net(x)


class MLPLifter(nn.Module):
    """Per-frame 2D-to-3D lifter (Martinez et al. 2017). Build with :func:`train_mlp_lifter`.

    Args:
        width: hidden width (1024 in the paper).
        num_blocks: residual blocks (2 in the paper).
        dropout: dropout probability (0.5 in the paper; 0.2 here, for short CPU training).
        ref_lengths: ``(len(SCALE_BONES),)`` reference segment lengths, metres, for the scale
            estimate (the mean of the training motions).
    """

    def __init__(self, width: int = 1024, num_blocks: int = 2, dropout: float = 0.2,
                 ref_lengths: torch.Tensor | None = None):
        super().__init__()
        if width < 1 or num_blocks < 0 or not 0.0 <= dropout < 1.0:
            raise MotionPriorError(f"bad MLPLifter size: width={width}, num_blocks={num_blocks}, dropout={dropout}")
        self.width, self.num_blocks, self.dropout = int(width), int(num_blocks), float(dropout)
        d = NUM_JOINTS * 3
        self.inp = nn.Sequential(nn.Linear(d, width), nn.BatchNorm1d(width), nn.ReLU(), nn.Dropout(dropout))
        self.blocks = nn.Sequential(*[_Block(width, dropout) for _ in range(num_blocks)])
        self.out = nn.Linear(width, d)
        ref = torch.as_tensor(DEFAULT_BONE_LENGTHS if ref_lengths is None else ref_lengths, dtype=torch.float32)
        self.register_buffer("ref_lengths", ref.clone())
        for name in ("in_mean", "out_mean"):
            self.register_buffer(name, torch.zeros(d))
        for name in ("in_std", "out_std"):
            self.register_buffer(name, torch.ones(d))

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        """``(B, J, 3)`` features of :func:`lift_features` -> ``(B, J, 3)`` root-relative 3D."""
        x = (features.reshape(features.shape[0], -1) - self.in_mean) / self.in_std
        y = self.out(self.blocks(self.inp(x)))
        return (y * self.out_std + self.out_mean).reshape(-1, NUM_JOINTS, 3)

    @torch.no_grad()
    def lift(self, points2d, scale: float | None = None, *, observed_xy: bool = False,
             batch_size: int = 4096) -> torch.Tensor:
        """Lift a 2D sequence to 3D.

        Args:
            points2d: ``(T, J, 2)`` pixels, u right, v down; NaN marks a missing point.
            scale: pixels per metre if known; ``None`` estimates it from the 2D points.
            observed_xy: keep the x, y of the visible points from the input (under an
                orthographic camera they are the camera-frame x, y up to scale and translation)
                and use the network only for depth and for the missing points. Off by default,
                as in the paper, where the network predicts all three coordinates.

        Returns:
            ``(T, J, 3)`` float32, camera frame (x right, y down, z away), metres of a body with
            the training motions' mean proportions (true metres when ``scale`` is given); x, y
            fit the input 2D divided by the scale; the pelvis is at depth 0 in every frame.

        Raises:
            MotionPriorError: wrong shape or every point missing.
        """
        p = check_points2d(points2d)
        if scale is None:
            s = float(estimate_scale_batch(p[None], self.ref_lengths.double())[0])
        else:
            s = float(scale)
        if not (math.isfinite(s) and s > 0):
            raise MotionPriorError("cannot estimate the image scale: too few visible points in points2d")
        norm = (p / s).to(torch.float32)
        feats, _ = lift_features(norm)
        was_training = self.training
        self.eval()
        try:
            rel = torch.cat([self(feats[i : i + batch_size]) for i in range(0, len(feats), batch_size)])
        finally:
            self.train(was_training)
        return _place(rel, norm, observed_xy).to(torch.float32)

    def config(self) -> dict:
        return {"width": self.width, "num_blocks": self.num_blocks, "dropout": self.dropout}

    def save(self, path: str | os.PathLike) -> Path:
        """Write the lifter to ``path`` atomically (a temporary file, then ``os.replace``)."""
        blob = {"format": FORMAT, "version": FORMAT_VERSION, "config": self.config(),
                "state_dict": self.state_dict()}
        return atomic_write(path, lambda tmp: torch.save(blob, tmp))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "MLPLifter":
        """Read a lifter written by :meth:`save` (in eval mode)."""
        try:
            blob = torch.load(Path(path), map_location="cpu", weights_only=True)
        except FileNotFoundError:
            raise
        except Exception as exc:  # noqa: BLE001 - any unpickling failure means a bad file
            raise CheckpointError(f"{path}: not a readable MLP lifter checkpoint ({exc})") from exc
        if not isinstance(blob, dict) or blob.get("format") != FORMAT:
            raise CheckpointError(f"{path}: not an MLP lifter checkpoint")
        if blob.get("version") != FORMAT_VERSION:
            raise CheckpointError(f"{path}: MLP lifter format version {blob.get('version')}, expected {FORMAT_VERSION}")
        model = cls(**blob["config"])
        try:
            model.load_state_dict(blob["state_dict"])
        except RuntimeError as exc:
            raise CheckpointError(f"{path}: weights do not match the config ({exc})") from exc
        return model.eval()


def _place(rel: torch.Tensor, norm2d: torch.Tensor, observed_xy: bool = False) -> torch.Tensor:
    """Translate root-relative predictions ``(T, J, 3)`` so that their x, y fit the visible points
    of ``norm2d`` ``(T, J, 2)`` (least squares per frame); with
    ``observed_xy`` the visible points then take their x, y from ``norm2d``. The pelvis is put
    at depth 0; frames without a visible point are interpolated in time from their neighbours."""
    seen = ~torch.isnan(norm2d[..., 0])
    w = seen.to(rel.dtype)[..., None]
    diff = torch.nan_to_num(norm2d, nan=0.0).to(rel.dtype) - rel[..., :2]
    shift = (diff * w).sum(1) / w.sum(1).clamp_min(1.0)  # (T, 2)
    shift = interpolate_time(shift, seen.any(1))
    out = rel.clone()
    out[..., :2] += shift[:, None, :]
    out[..., 2] -= rel[:, _PELVIS : _PELVIS + 1, 2]
    if observed_xy:
        out[..., :2] = torch.where(seen[..., None], norm2d.to(rel.dtype), out[..., :2])
    # a frame with no visible point tells the network nothing: interpolate it in time
    return interpolate_time(out, seen.any(1))


@dataclass
class MLPTrainConfig:
    """Training settings of :func:`train_mlp_lifter` (angles in degrees, lengths in metres)."""

    epochs: int = 3
    batch_size: int = 256
    width: int = 1024
    num_blocks: int = 2
    dropout: float = 0.2  # 0.5 in the paper; 0.2 converges better in the short CPU runs here
    lr: float = 1e-3
    lr_final: float = 1e-4  # exponential decay over the run
    weight_decay: float = 0.0
    clip_frames: int = 60  # frames per rendered clip (one camera, one scale estimate)
    max_pitch: float = 15.0  # camera pitch uniform in [-max_pitch, max_pitch]
    max_roll: float = 5.0
    scale_range: tuple[float, float] = (60.0, 600.0)  # pixels per metre
    max_noise: float = 0.01  # 2D noise std, uniform per clip in [0, max_noise] metres
    max_missing: float = 0.3  # per clip, points dropped with a rate uniform in [0, max_missing]
    missing_clip_share: float = 0.5  # share of clips with missing points at all
    seed: int = 0


def _clips(motions: list[Motion], clip_frames: int) -> list[torch.Tensor]:
    """World joints of the motions cut into clips of about ``clip_frames`` frames (float32)."""
    clips = []
    for m in motions:
        j = torch.as_tensor(m.joints, dtype=torch.float32)
        n = max(1, round(len(j) / clip_frames))
        clips.extend(torch.tensor_split(j, n))
    return [c for c in clips if len(c)]


def _render_with(clips: list[torch.Tensor], renderer, ref: torch.Tensor,
                 rng) -> tuple[torch.Tensor, torch.Tensor]:
    """:func:`_render` with the cameras and 2D errors of ``renderer`` (see
    :data:`~motionprior.baselines.tcn_lifter.Renderer`); the targets at the scale the input is
    normalised by, as there."""
    feats, targets = [], []
    for c in clips:
        uv, cam, _ = renderer(c.to(torch.float64), rng)
        rel = cam - cam[:, _PELVIS : _PELVIS + 1]
        seen = torch.isfinite(uv).all(-1)
        duv = (uv - uv[:, _PELVIS : _PELVIS + 1]).norm(dim=-1)
        dxy = rel[..., :2].norm(dim=-1)
        ok = seen & seen[:, _PELVIS : _PELVIS + 1] & (dxy > 0.05)
        s_true = float(duv[ok].sum() / dxy[ok].sum()) if bool(ok.any()) else float("nan")
        s_est = estimate_scale_batch(uv[None], ref)[0]
        if not (torch.isfinite(s_est) and s_est > 0 and math.isfinite(s_true)):
            continue
        f, _ = lift_features(uv / s_est)
        feats.append(f)
        targets.append(rel * (s_true / s_est))
    return torch.cat(feats).float(), torch.cat(targets).float()


def _render(clips: list[torch.Tensor], cfg: MLPTrainConfig, ref: torch.Tensor,
            gen: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    """One random camera per clip -> ``(features (N, J, 3), targets (N, J, 3))`` over all frames."""
    n = len(clips)
    u = lambda lo, hi, k=n: lo + (hi - lo) * torch.rand(k, generator=gen, dtype=torch.float64)
    theta = u(0.0, 2 * math.pi)
    pitch = u(-math.radians(cfg.max_pitch), math.radians(cfg.max_pitch))
    roll = u(-math.radians(cfg.max_roll), math.radians(cfg.max_roll))
    scale = torch.exp(u(math.log(cfg.scale_range[0]), math.log(cfg.scale_range[1])))
    offset = u(0.0, 1000.0, 2 * n).reshape(n, 2)
    noise = u(0.0, cfg.max_noise)
    rate = u(0.0, cfg.max_missing) * (torch.rand(n, generator=gen, dtype=torch.float64) < cfg.missing_clip_share)
    feats, targets = [], []
    for i, c in enumerate(clips):
        c = c.to(torch.float64)
        uv = project(c, theta[i], scale[i], offset[i], pitch=pitch[i], roll=roll[i])
        cam = to_camera(c - c[:, _PELVIS : _PELVIS + 1], theta[i], pitch=pitch[i], roll=roll[i])
        uv = uv + scale[i] * noise[i] * torch.randn(uv.shape, generator=gen, dtype=torch.float64)
        drop = torch.rand(uv.shape[:-1], generator=gen, dtype=torch.float64) < rate[i]
        uv = uv.masked_fill(drop[..., None], float("nan"))
        s_est = estimate_scale_batch(uv[None], ref)[0]
        s_est = s_est if torch.isfinite(s_est) and s_est > 0 else scale[i]
        f, _ = lift_features(uv / s_est)
        feats.append(f)
        targets.append(cam * (scale[i] / s_est))
    return torch.cat(feats).float(), torch.cat(targets).float()


def _standardise(x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    flat = x.reshape(len(x), -1).double()
    return flat.mean(0).float(), flat.std(0).clamp_min(1e-4).float()


def train_mlp_lifter(motions: list[Motion], *, epochs: int = 3, seed: int = 0,
                     batch_size: int = 256, width: int = 1024, log=None, renderer=None, **options) -> MLPLifter:
    """Train an :class:`MLPLifter` on motions rendered from random cameras.

    Args:
        motions: training motions (metres, Y up).
        epochs: passes over all frames; each draws new cameras, noise and missing points.
        seed: makes the run deterministic (weights, dropout, cameras); the global RNG state is
            left untouched (everything runs inside ``torch.random.fork_rng``).
        batch_size, width: see :class:`MLPTrainConfig`; further fields of it by keyword.
        log: optional ``callable(str)`` for a line per epoch.
        renderer: optional cameras and 2D errors of the training clips instead of the built-in
            orthographic ones (a :data:`~motionprior.baselines.tcn_lifter.Renderer`, e.g. the
            real-camera protocol's :func:`~motionprior.evaluation.real_camera.training_renderer`).

    Returns:
        the trained lifter, in eval mode. About a minute on one CPU thread for ~50k frames with
        the defaults (width 1024, 3 epochs).

    Example:
        >>> from motionprior.synth import generate_dataset
        >>> lifter = train_mlp_lifter(generate_dataset(1, 2, num_frames=30), epochs=1, width=32)
        >>> lifter.width
        32
    """
    cfg = MLPTrainConfig(epochs=epochs, batch_size=batch_size, width=width, seed=seed, **options)
    if not motions:
        raise MotionPriorError("train_mlp_lifter needs at least one training motion")
    if cfg.epochs < 1 or cfg.batch_size < 2:
        raise MotionPriorError(f"epochs must be >= 1 and batch_size >= 2; got {cfg.epochs}, {cfg.batch_size}")
    ref = reference_lengths(list(motions))
    clips = _clips(list(motions), cfg.clip_frames)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(cfg.seed)
        gen = torch.Generator().manual_seed(cfg.seed)
        model = MLPLifter(cfg.width, cfg.num_blocks, cfg.dropout, ref_lengths=ref)
        rng = None
        if renderer is not None:
            import numpy as np

            rng = np.random.default_rng(cfg.seed)
        render = (lambda: _render(clips, cfg, ref, gen)) if renderer is None else (
            lambda: _render_with(clips, renderer, ref.to(torch.float64), rng))
        feats, targets = render()
        model.in_mean, model.in_std = _standardise(feats)
        model.out_mean, model.out_std = _standardise(targets)
        steps_per_epoch = max(1, len(feats) // cfg.batch_size)
        opt = torch.optim.Adam(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
        gamma = (cfg.lr_final / cfg.lr) ** (1.0 / max(1, cfg.epochs * steps_per_epoch - 1))
        sched = torch.optim.lr_scheduler.ExponentialLR(opt, gamma)
        model.train()
        for epoch in range(cfg.epochs):
            t0 = time.perf_counter()
            if epoch > 0:
                feats, targets = render()
            order = torch.randperm(len(feats), generator=gen)
            total = 0.0
            for k in range(steps_per_epoch):
                idx = order[k * cfg.batch_size : (k + 1) * cfg.batch_size]
                pred = model(feats[idx])
                loss = (pred - targets[idx]).norm(dim=-1).mean()  # MPJPE, root-relative
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                sched.step()
                total += float(loss.detach())
            if log is not None:
                log(f"epoch {epoch + 1}/{cfg.epochs}: loss {1000 * total / steps_per_epoch:.1f} mm "
                    f"({time.perf_counter() - t0:.1f} s)")
    return model.eval()
