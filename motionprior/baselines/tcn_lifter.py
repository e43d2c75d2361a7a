"""A VideoPose3D-style temporal lifter (Pavllo et al. 2019): dilated 1D convolutions over the
2D track, a 27-frame receptive field by default, one 3D pose per frame.

Architecture (the paper's, narrower for CPU training): a ``Conv1d(3J -> C, kernel 3)`` with
BatchNorm, ReLU and dropout 0.25, then ``B`` residual blocks, block ``b`` a
``Conv1d(C -> C, kernel 3, dilation 3^b)`` and a ``Conv1d(C -> C, kernel 1)``, each with
BatchNorm, ReLU and dropout, the input sliced to the output's frames added back; then
``Conv1d(C -> 3J, kernel 1)``. ``B = 2`` gives a receptive field of ``3^(B+1) = 27`` frames,
``B = 3`` 81.

Input per frame (:func:`tcn_features`): the 2D pose relative to its root and divided by the
clip's image scale (:func:`~motionprior.baselines.flat.estimate_scale`, pixels per metre of a
reference body), missing points at 0 with a visibility channel (the paper has none; here
detectors drop points), and the root's image position normalised to the image width as the
paper normalises all points (``u / W * 2 - 1``, ``v / W * 2 - H / W``). With cameras of every
heading, distance and focal length, the root-relative, scale-free pose generalises from little
data better than the paper's absolute coordinates (docs/evaluation-notes.md). Output: the
joints relative to the pelvis in the camera frame (x right, y down, z away), in the metres of
a body of the training motions' mean proportions (as the MLP lifter's: the size is not in the
scale-free input). Training as in the paper: Adam (amsgrad) at
1e-3 decayed by 0.95 per epoch, MPJPE loss, batches of sequence chunks (one forward pass gives
the poses of all the chunk's frames that see a full receptive field), and horizontal flips of
the input and output as augmentation. The training 2D comes from a renderer that films each
training clip with a new random camera every epoch (e.g. the real-camera protocol's).

Example:
    >>> import numpy as np, torch
    >>> from motionprior.synth import generate_dataset
    >>> from motionprior.evaluation.real_camera import training_renderer
    >>> motions = generate_dataset(1, 2, num_frames=60, seed=0)
    >>> lifter = train_tcn_lifter(motions, training_renderer(), epochs=1, channels=32, seed=0)
    >>> lifter.lift(torch.full((40, 20, 2), 500.0) + torch.randn(40, 20, 2), (1920, 1080)).shape
    torch.Size([40, 20, 3])
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import torch
from torch import nn

from ..atomic import atomic_write
from ..errors import CheckpointError, MotionPriorError
from ..motion import Motion
from ..skeleton import JOINT_INDEX, LR_SWAP, NUM_JOINTS
from .flat import check_points2d

__all__ = ["FORMAT", "FORMAT_VERSION", "Renderer", "TCNLifter", "TCNTrainConfig", "train_tcn_lifter"]

FORMAT = "motionprior.tcn_lifter"
FORMAT_VERSION = 1

_PELVIS = JOINT_INDEX["pelvis"]

#: ``render(world (T, J, 3) float64 metres, rng) -> (uv (T, J, 2) pixels with NaN, camera-frame
#: joints (T, J, 3) metres, image_size (W, H))``: one clip filmed by one random camera.
Renderer = Callable[[torch.Tensor, np.random.Generator], tuple[torch.Tensor, torch.Tensor, tuple[int, int]]]


def tcn_features(points2d: torch.Tensor, image_size, ref_lengths=None) -> torch.Tensor:
    """``(T, J, 2)`` pixels (NaN missing) -> ``(T, J + 1, 3)``: per joint the root-relative,
    scale-normalised x, y and the visibility, then the root's width-normalised image position
    (and 1). See the module docstring."""
    from .flat import estimate_scale_batch
    from .mlp_lifter import lift_features

    W, H = image_size
    p = points2d.to(torch.float64)
    s = estimate_scale_batch(p[None], ref_lengths)[0]
    s = s if torch.isfinite(s) and s > 0 else torch.tensor(float(H) / 1.7, dtype=torch.float64)
    rel, root = lift_features(p / s)                                          # (T, J, 3), (T, 2) in metres
    root_px = root * s
    pos = torch.stack([root_px[:, 0] / W * 2 - 1, root_px[:, 1] / W * 2 - H / W, torch.ones_like(root_px[:, 0])], -1)
    seen_any = torch.isfinite(p).all(-1).any(-1)
    pos = torch.where(seen_any[:, None], pos, torch.zeros_like(pos))
    return torch.cat([rel, pos[:, None]], 1).to(points2d.dtype)


class _Block(nn.Module):
    def __init__(self, channels: int, dilation: int, dropout: float):
        super().__init__()
        self.dilation = dilation
        self.net = nn.Sequential(
            nn.Conv1d(channels, channels, 3, dilation=dilation, bias=False), nn.BatchNorm1d(channels), nn.ReLU(),
            nn.Dropout(dropout),
            nn.Conv1d(channels, channels, 1, bias=False), nn.BatchNorm1d(channels), nn.ReLU(), nn.Dropout(dropout))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x[..., self.dilation:-self.dilation] + self.net(x)


class TCNLifter(nn.Module):
    """Temporal-convolution 2D-to-3D lifter. Build with :func:`train_tcn_lifter`.

    Args:
        channels: convolution channels (1024 in the paper).
        blocks: residual blocks; the receptive field is ``3^(blocks+1)`` frames.
        dropout: dropout probability (0.25 in the paper).
    """

    def __init__(self, channels: int = 256, blocks: int = 2, dropout: float = 0.25):
        super().__init__()
        if channels < 1 or blocks < 0 or not 0.0 <= dropout < 1.0:
            raise MotionPriorError(f"bad TCNLifter size: channels={channels}, blocks={blocks}, dropout={dropout}")
        self.channels, self.blocks, self.dropout = int(channels), int(blocks), float(dropout)
        d = NUM_JOINTS * 3
        self.inp = nn.Sequential(nn.Conv1d(d + 3, channels, 3, bias=False), nn.BatchNorm1d(channels), nn.ReLU(),
                                 nn.Dropout(dropout))
        self.body = nn.Sequential(*[_Block(channels, 3 ** (b + 1), dropout) for b in range(blocks)])
        self.out = nn.Conv1d(channels, d, 1)
        self.register_buffer("ref_lengths", torch.zeros(0))

    def _ref(self):
        return None if self.ref_lengths.numel() == 0 else self.ref_lengths.double()

    @property
    def receptive_field(self) -> int:
        return 3 ** (self.blocks + 1)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        """``(B, T, J + 1, 3)`` features -> ``(B, T - RF + 1, J, 3)`` pelvis-relative 3D (metres)."""
        B, T = features.shape[:2]
        x = features.reshape(B, T, -1).transpose(1, 2)
        y = self.out(self.body(self.inp(x)))
        return y.transpose(1, 2).reshape(B, -1, NUM_JOINTS, 3)

    def config(self) -> dict:
        return {"channels": self.channels, "blocks": self.blocks, "dropout": self.dropout}

    def save(self, path: str | os.PathLike) -> Path:
        """Write the lifter to ``path`` atomically (a temporary file, then ``os.replace``)."""
        blob = {"format": FORMAT, "version": FORMAT_VERSION, "config": self.config(),
                "ref_lengths": self.ref_lengths.clone(), "state_dict": self.state_dict()}
        return atomic_write(path, lambda tmp: torch.save(blob, tmp))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "TCNLifter":
        """Read a lifter written by :meth:`save` (in eval mode; ``weights_only`` and ``strict``)."""
        try:
            blob = torch.load(Path(path), map_location="cpu", weights_only=True)
        except FileNotFoundError:
            raise
        except Exception as exc:  # noqa: BLE001 - any unpickling failure means a bad file
            raise CheckpointError(f"{path}: not a readable TCN lifter checkpoint ({exc})") from exc
        if not isinstance(blob, dict) or blob.get("format") != FORMAT:
            raise CheckpointError(f"{path}: not a TCN lifter checkpoint")
        if blob.get("version") != FORMAT_VERSION:
            raise CheckpointError(f"{path}: TCN lifter format version {blob.get('version')}, expected {FORMAT_VERSION}")
        try:
            model = cls(**blob["config"])
            model.ref_lengths = blob["ref_lengths"]
            model.load_state_dict(blob["state_dict"], strict=True)
        except (TypeError, KeyError, RuntimeError, MotionPriorError) as exc:
            raise CheckpointError(f"{path}: weights do not match the config ({exc})") from exc
        return model.eval()

    @torch.no_grad()
    def lift(self, points2d, image_size) -> torch.Tensor:
        """``(T, J, 2)`` pixels (NaN missing) -> ``(T, J, 3)`` float32 pelvis-relative camera-frame
        joints, metres; the sequence's ends are padded by repeating its first and last frame."""
        p = check_points2d(points2d)
        f = tcn_features(p, image_size, self._ref()).to(torch.float32)
        half = self.receptive_field // 2
        f = torch.cat([f[:1].expand(half, -1, -1), f, f[-1:].expand(half, -1, -1)])
        was = self.training
        self.eval()
        try:
            out = self(f[None])[0]
        finally:
            self.train(was)
        return out.to(torch.float32)


@dataclass
class TCNTrainConfig:
    """Settings of :func:`train_tcn_lifter`."""

    epochs: int = 20
    channels: int = 256
    blocks: int = 2
    dropout: float = 0.25
    lr: float = 1e-3
    lr_decay: float = 0.95          # per epoch, as in the paper
    chunk_outputs: int = 64         # poses per training chunk (the chunk is RF - 1 frames longer)
    batch_chunks: int = 16
    clip_frames: int = 150          # frames per rendered clip (one camera)
    flip: bool = True
    seed: int = 0


def _scale_ratio(uv: torch.Tensor, cam: torch.Tensor, ref) -> float:
    """A rendered clip's true pixels per metre over the 2D scale estimate (1 where either is
    not measurable)."""
    from .flat import estimate_scale_batch

    rel = cam - cam[:, _PELVIS:_PELVIS + 1]
    seen = torch.isfinite(uv).all(-1)
    duv = (uv - uv[:, _PELVIS:_PELVIS + 1]).norm(dim=-1)
    dxy = rel[..., :2].norm(dim=-1)
    ok = seen & seen[:, _PELVIS:_PELVIS + 1] & (dxy > 0.05)
    s_est = float(estimate_scale_batch(uv.to(torch.float64)[None], ref)[0])
    if not bool(ok.any()) or not s_est > 0:
        return 1.0
    return float(duv[ok].sum() / dxy[ok].sum()) / s_est


def _flip(features: torch.Tensor, targets: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Horizontal flip: x negated (the joints' and the root's) and left/right swapped."""
    swap = list(LR_SWAP) + [NUM_JOINTS]
    f = features[..., swap, :].clone()
    f[..., 0] = torch.where(f[..., 2] > 0, -f[..., 0], f[..., 0])
    t = targets[..., list(LR_SWAP), :].clone()
    t[..., 0] = -t[..., 0]
    return f, t


def train_tcn_lifter(motions: list[Motion], renderer: Renderer, *, epochs: int = 20, seed: int = 0, log=None,
                     **options) -> TCNLifter:
    """Train a :class:`TCNLifter` on motions filmed by ``renderer`` (a new camera per clip and epoch).

    Args:
        motions: training motions (metres, Y up), at the frame rate the lifter will see.
        renderer: see :data:`Renderer`.
        epochs, seed: passes over the clips; the run's seed (the global RNG is left alone).
        log: optional ``callable(str)``, a line per epoch.
        options: further fields of :class:`TCNTrainConfig`.
    """
    cfg = TCNTrainConfig(epochs=epochs, seed=seed, **options)
    if not motions:
        raise MotionPriorError("train_tcn_lifter needs at least one training motion")
    if cfg.epochs < 1 or cfg.chunk_outputs < 1 or cfg.batch_chunks < 1:
        raise MotionPriorError(f"epochs, chunk_outputs and batch_chunks must be >= 1; got {cfg}")
    clips = []
    for m in motions:
        j = torch.as_tensor(m.joints, dtype=torch.float64)
        n = max(1, round(len(j) / cfg.clip_frames))
        clips.extend(c for c in torch.tensor_split(j, n) if len(c) >= 2)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(cfg.seed)
        rng = np.random.default_rng(cfg.seed)
        gen = torch.Generator().manual_seed(cfg.seed)
        from .flat import reference_lengths

        model = TCNLifter(cfg.channels, cfg.blocks, cfg.dropout)
        model.ref_lengths = reference_lengths(list(motions)).to(torch.float32)
        rf = model.receptive_field
        opt = torch.optim.Adam(model.parameters(), lr=cfg.lr, amsgrad=True)
        sched = torch.optim.lr_scheduler.ExponentialLR(opt, cfg.lr_decay)
        for epoch in range(cfg.epochs):
            t0 = time.perf_counter()
            feats, targets = [], []
            for c in clips:
                uv, cam, size = renderer(c, rng)
                f = tcn_features(uv, size, model._ref()).to(torch.float32)
                # the targets in the units the input is normalised by, as the MLP's: a body's
                # size is not in its scale-free 2D, and a metric target would make the loss
                # mostly the size the network cannot know
                t = ((cam - cam[:, _PELVIS:_PELVIS + 1]) * _scale_ratio(uv, cam, model._ref())).to(torch.float32)
                half = rf // 2
                f = torch.cat([f[:1].expand(half, -1, -1), f, f[-1:].expand(half, -1, -1)])
                # chunks of ``span`` frames whose outputs cover the clip
                T = t.shape[0]
                for s in range(0, T, cfg.chunk_outputs):
                    e = min(T, s + cfg.chunk_outputs)
                    s = max(0, e - cfg.chunk_outputs) if T >= cfg.chunk_outputs else 0
                    ff, tt = f[s:s + (e - s) + rf - 1], t[s:e]
                    if tt.shape[0] < cfg.chunk_outputs:  # a clip shorter than a chunk: pad the end
                        pad = cfg.chunk_outputs - tt.shape[0]
                        ff = torch.cat([ff, ff[-1:].expand(pad, -1, -1)])
                        tt = torch.cat([tt, torch.full_like(tt[:1], float("nan")).expand(pad, -1, -1)])
                    feats.append(ff)
                    targets.append(tt)
            feats, targets = torch.stack(feats), torch.stack(targets)
            order = torch.randperm(len(feats), generator=gen)
            model.train()
            total, steps = 0.0, 0
            for k in range(0, len(order), cfg.batch_chunks):
                idx = order[k:k + cfg.batch_chunks]
                if len(idx) < 2:
                    continue
                f, t = feats[idx], targets[idx]
                if cfg.flip:
                    flip = torch.rand(len(idx), generator=gen) < 0.5
                    if bool(flip.any()):
                        ff, tt = _flip(f[flip], t[flip])
                        f, t = f.clone(), t.clone()
                        f[flip], t[flip] = ff, tt
                pred = model(f)
                ok = torch.isfinite(t).all(-1)
                loss = (pred - torch.nan_to_num(t)).norm(dim=-1)[ok].mean()
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                total += float(loss.detach())
                steps += 1
            sched.step()
            if log is not None:
                log(f"tcn epoch {epoch + 1}/{cfg.epochs}: loss {1000 * total / max(1, steps):.1f} mm "
                    f"({time.perf_counter() - t0:.1f} s)")
    return model.eval()


def place_in_camera(relative: torch.Tensor, points2d: torch.Tensor, focal: float, center,
                    smooth: float = 2.0, robust_iters: int = 3) -> torch.Tensor:
    """Pelvis-relative camera-frame joints ``(T, J, 3)`` put at the translation per frame that best
    reprojects them onto ``points2d (T, J, 2)`` under a pinhole camera (linear least squares on
    ``(u - c)(z + t_z) = f (x + t_x)``, as SPIN and CLIFF place their bodies), re-weighted
    ``robust_iters`` times against points far from the fit (Cauchy weights at 5 % of the body's
    image height), so that a detector's wild point does not throw the body off; frames without
    two visible points take the nearest frame's translation. The translations are then smoothed
    over time by a Gaussian of ``smooth`` frames (0: none), as a temporal lifter's trajectory is.

    Returns:
        ``(T, J, 3)`` float64 metres, camera frame, absolute depth (at least 0.1 m).
    """
    from .flat import interpolate_time

    X = relative.to(torch.float64)
    y = points2d.to(torch.float64)
    c = torch.as_tensor(center, dtype=torch.float64)
    seen = torch.isfinite(y).all(-1)                                        # (T, J)
    d = torch.where(seen[..., None], y - c, torch.zeros_like(y))           # (T, J, 2)
    T, J = seen.shape
    # rows: f t_x - d_u t_z = d_u z - f x ; f t_y - d_v t_z = d_v z - f y
    A = torch.zeros(T, J, 2, 3, dtype=torch.float64)
    A[..., 0, 0] = focal
    A[..., 1, 1] = focal
    A[..., 0, 2] = -d[..., 0]
    A[..., 1, 2] = -d[..., 1]
    b = torch.stack([d[..., 0] * X[..., 2] - focal * X[..., 0], d[..., 1] * X[..., 2] - focal * X[..., 1]], -1)
    v = torch.where(seen, y[..., 1], torch.full_like(y[..., 1], float("nan")))
    height = torch.nanquantile(v, 0.95, dim=1) - torch.nanquantile(v, 0.05, dim=1)      # (T,) pixels
    height = torch.nan_to_num(height, nan=100.0).clamp_min(10.0)
    w = seen.to(torch.float64)
    for it in range(robust_iters + 1):
        Aw, bw = A * w[..., None, None], b * w[..., None]
        AtA = torch.einsum("tjki,tjkl->til", Aw, A) + 1e-9 * torch.eye(3, dtype=torch.float64)
        Atb = torch.einsum("tjki,tjk->ti", Aw, b)
        t = torch.linalg.solve(AtA, Atb)                                    # (T, 3)
        if it == robust_iters:
            break
        Xt = X + t[:, None, :]
        uv = c + focal * Xt[..., :2] / Xt[..., 2:].clamp_min(1e-3)
        r = torch.where(seen[..., None], uv - y, torch.zeros_like(y)).norm(dim=-1)
        w = seen.to(torch.float64) / (1.0 + (r / (0.05 * height[:, None])) ** 2)
    ok = seen.sum(1) >= 2
    t = interpolate_time(t, ok) if bool(ok.any()) else torch.tensor([0.0, 0.0, 5.0], dtype=torch.float64).expand(T, 3)
    t = t.clone()
    t[:, 2] = t[:, 2].clamp_min(0.1)
    if smooth > 0 and T > 1:
        from ..reconstruct.contact import gaussian_smooth

        t = gaussian_smooth(t, smooth)
    return X + t[:, None, :]


__all__ += ["place_in_camera", "tcn_features"]
