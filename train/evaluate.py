"""Evaluate reconstruct() against baselines on held-out motion: ``python train/evaluate.py data=cmu``.

Two protocols (``protocol=orthographic|real_camera``):

* ``orthographic`` (the default): every held-out motion rendered by the paper's orthographic
  camera (yaw 0-360 deg, scale, translation) in five variants (clean, 2 px noise, 20 % missing
  in runs, 5 % outliers, all three);
* ``real_camera``: clips of the held-out motions filmed by random static pinhole cameras (tilt,
  height, focal length, distance; :mod:`motionprior.evaluation.real_camera`), clean, with a
  detector's errors, and with its left/right swaps on top; the learned baselines trained on the
  same training motions filmed by the same cameras with the same 2D errors.

The table of metrics is printed, written to TensorBoard and to a markdown file.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import hydra
import numpy as np
from omegaconf import DictConfig, OmegaConf

from motionprior.atomic import atomic_write
from motionprior.datasets import build_dataset, split_by_subject
from motionprior.evaluation import markdown_table, render_case, score
from motionprior.prior import PriorConfig, SnippetPrior
from motionprior.reconstruct import ReconstructConfig, reconstruct
from motionprior.reconstruct.config import FAST
from motionprior.snippets import SnippetLayout, snippets_from_motions

CONFIGS = str(Path(__file__).resolve().parent.parent / "configs")


def provenance() -> str:
    """A line saying how a table was made: the command, the commit, the machine and the time."""
    import datetime
    import os
    import platform
    import subprocess

    import torch

    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                cwd=Path(__file__).resolve().parent, timeout=10).stdout.strip() or "unknown"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True, cwd=Path(__file__).resolve().parent, timeout=10).stdout.strip()
        commit += " (with uncommitted changes)" if dirty else ""
    except (OSError, subprocess.SubprocessError):
        commit = "unknown"
    cmd = " ".join(["python train/evaluate.py", *sys.argv[1:]])
    when = datetime.datetime.now().strftime("%Y-%m-%d %H:%M")
    machine = f"{platform.machine()}, {os.cpu_count()} cores, torch {torch.__version__} ({torch.get_num_threads()} threads)"
    return f"Made by `{cmd}` at commit {commit} on {when}, {machine}."


def _split(cfg, motions):
    data = OmegaConf.to_container(cfg.data, resolve=True)
    if cfg.split == "cross_rig":
        test = [m for m in motions if f"/{cfg.holdout_rig}/" in m.source]
        train = [m for m in motions if f"/{cfg.holdout_rig}/" not in m.source]
        if not test or not train:
            raise ValueError(f"split=cross_rig: holdout_rig={cfg.holdout_rig!r} selects {len(test)} of {len(motions)} motions")
        return train, test
    split = split_by_subject(motions, data.get("val_subjects") or (), data.get("val_fraction", 0.0))
    return split.train, split.val


def _fit(train, prior_cfg: dict, fps: float, K: int | None = None) -> SnippetPrior:
    p = dict(prior_cfg)
    snip = p.pop("snippets")
    if K is not None:
        p["num_components"] = K
    x = snippets_from_motions(train, snip["length"], snip["stride"], mirror=snip["mirror"])
    return SnippetPrior(PriorConfig(**p), SnippetLayout(length=snip["length"], fps=fps)).fit(x)


def _methods(cfg, train, prior):
    """name -> callable(points2d) -> joints3d, built lazily so unused baselines cost nothing."""
    rc = ReconstructConfig(**OmegaConf.to_container(cfg.reconstruct, resolve=True))
    prior_cfg = OmegaConf.to_container(cfg.prior, resolve=True)
    def ours(p, **options):
        res = reconstruct(p, prior, config=rc, **options)
        return res.joints3d, res.joint_std

    makers = {
        "ours": lambda: ours,
        "ours_fast": lambda: (lambda p: ours(p, **FAST)),
        "ours_no_robust": lambda: (lambda p: ours(p, robust=False)),
        "ours_no_alignment": lambda: (lambda p: ours(p, align_depth=False)),
        "ours_no_contact": lambda: (lambda p: ours(p, ground_contact=False)),
        "autograd_only": lambda: (lambda p: reconstruct(p, prior, config=rc, closed_form=False,
                                                        refine_steps=int(cfg.autograd_steps)).joints3d),
        "single_gaussian": lambda: (lambda g: (lambda p: reconstruct(p, g, config=rc).joints3d))(
            _fit(train, prior_cfg, float(cfg.fps), K=1)),
    }

    def nearest():
        from motionprior.baselines import NearestSnippetLifter

        nn = NearestSnippetLifter.from_motions(train)
        return lambda p: nn.lift(p)

    def mlp():
        from motionprior.baselines import train_mlp_lifter

        lifter = train_mlp_lifter(train, epochs=int(cfg.mlp_epochs), seed=int(cfg.seed))
        return lambda p: lifter.lift(p)

    def flat():
        from motionprior.baselines import flat_lift

        return flat_lift

    makers.update(nearest=nearest, mlp=mlp, flat=flat)
    unknown = [m for m in cfg.methods if m not in makers]
    if unknown:
        raise ValueError(f"unknown method(s) {unknown}; expected some of {sorted(makers)}")
    return {m: makers[m]() for m in cfg.methods}


def _real_methods(cfg, train, prior, variant: str) -> dict:
    """name -> ``case -> (RealPrediction, seconds)`` for the real-camera protocol; the learned
    baselines are trained with ``variant``'s 2D errors (and cached per kind of errors)."""
    from motionprior.evaluation import methods as M
    from motionprior.evaluation.real_camera import training_renderer

    rc = ReconstructConfig(**OmegaConf.to_container(cfg.reconstruct, resolve=True))
    real = cfg.real_camera
    renderer = training_renderer(variant)
    log = (lambda line: print(line, file=sys.stderr)) if cfg.progress else None

    def cached(kind: str, settings: dict, train_fn, cls):
        """A learned baseline, trained once per training set and settings when ``real_camera.cache``
        names a folder (trained again if its file does not load)."""
        if not real.cache:
            return train_fn()
        import hashlib
        import json

        key = json.dumps({"kind": kind, "errors": variant, "seed": int(cfg.seed), "fps": float(cfg.fps),
                          "train": sorted(f"{m.name}:{m.num_frames}" for m in train), **settings}, sort_keys=True)
        path = Path(real.cache) / f"{kind}_{variant}_{hashlib.sha256(key.encode()).hexdigest()[:12]}.pt"
        if path.exists():
            try:
                return cls.load(path)
            except Exception as e:  # noqa: BLE001 - a stale or broken cache entry is trained again
                print(f"retraining {kind}: {path} did not load ({e})", file=sys.stderr)
        model = train_fn()
        path.parent.mkdir(parents=True, exist_ok=True)
        model.save(path)
        return model

    def tcn():
        from motionprior.baselines.tcn_lifter import TCNLifter, train_tcn_lifter

        settings = dict(epochs=int(real.tcn_epochs), channels=int(real.tcn_channels), blocks=int(real.tcn_blocks))
        lifter = cached("tcn", settings, lambda: train_tcn_lifter(train, renderer, seed=int(cfg.seed), log=log,
                                                                  **settings), TCNLifter)
        return M.relative_lifter(lambda p, size: lifter.lift(p, size))

    def mlp():
        from motionprior.baselines import MLPLifter, train_mlp_lifter

        epochs = int(real.mlp_epochs)
        lifter = cached("mlp", {"epochs": epochs}, lambda: train_mlp_lifter(
            train, epochs=epochs, seed=int(cfg.seed), renderer=renderer, log=log), MLPLifter)
        return M.relative_lifter(lambda p, size: lifter.lift(p))

    def nearest():
        from motionprior.baselines import NearestSnippetLifter

        nn = NearestSnippetLifter.from_motions(train)
        return M.relative_lifter(lambda p, size: nn.lift(p))

    def flat():
        from motionprior.baselines import flat_lift

        return M.relative_lifter(lambda p, size: flat_lift(p))

    makers = {"ours": lambda: M.ours(prior, rc), "ours_fast": lambda: M.ours(prior, rc, **FAST),
              "ours_orthographic": lambda: M.ours_orthographic(prior, rc),
              "tcn": tcn, "mlp": mlp, "nearest": nearest, "flat": flat}
    unknown = [m for m in real.methods if m not in makers]
    if unknown:
        raise ValueError(f"unknown real-camera method(s) {unknown}; expected some of {sorted(makers)}")
    return makers


def evaluate_real_camera(cfg: DictConfig, train, test, prior, writer=None) -> dict:
    """The real-camera protocol: ``results[variant][method] -> RealScores``."""
    from motionprior.errors import MotionPriorError
    from motionprior.evaluation.real_camera import (REAL_VARIANTS, clips, markdown_table_real, render_camera_case,
                                                     score_real)

    real = cfg.real_camera
    pieces = clips(test, int(real.clip_frames))
    if not pieces:
        raise ValueError(f"real_camera: no held-out clip of {real.clip_frames} frames")
    keep = np.linspace(0, len(pieces) - 1, min(int(real.max_clips), len(pieces))).round().astype(int)
    pieces = [pieces[i] for i in sorted(set(keep.tolist()))]
    results: dict = {}
    trained: dict = {}
    for v_i, variant in enumerate(real.variants):
        if variant not in REAL_VARIANTS:
            raise ValueError(f"unknown real-camera variant {variant!r}; expected some of {list(REAL_VARIANTS)}")
        rng = np.random.default_rng(int(cfg.seed) + 1000 * v_i)
        cases = []
        for m in pieces:
            try:
                cases.append(render_camera_case(m, variant, rng))
            except MotionPriorError as e:  # a clip no camera of the protocol keeps in view
                print(f"skipped {m.name}: {e}", file=sys.stderr)
        # the swaps variant's learned baselines are trained with the swaps, the others with the
        # detector's errors alone
        errors = "p_swaps" if REAL_VARIANTS[variant][1] else "p_detector"
        makers = _real_methods(cfg, train, prior, errors)
        results[variant] = {}
        for name in real.methods:
            key = (name, errors) if name in ("tcn", "mlp") else (name, None)
            if key not in trained:
                trained[key] = makers[name]()
            out = [trained[key](c) for c in cases]
            results[variant][name] = score_real([o[0] for o in out], cases, sum(o[1] for o in out))
            if cfg.progress:
                s = results[variant][name]
                print(f"{variant:<11} {name:<18} P-MPJPE {s.p_mpjpe:6.1f} (known f {s.p_mpjpe_known_focal:6.1f}) "
                      f"WA-MPJPE {s.wa_mpjpe:6.1f} mm", file=sys.stderr)
    table = markdown_table_real(results)
    n = len(pieces)
    header = (f"Real-camera protocol: {n} clips of up to {real.clip_frames} frames of the held-out motions, "
              f"seed {cfg.seed}. {provenance()}\n\n")
    return results, header + table


def evaluate(cfg: DictConfig, writer=None) -> dict:
    """Run the evaluation of ``cfg``; returns ``results[variant][method] -> Scores`` (or
    ``RealScores`` with ``protocol=real_camera``)."""
    data = OmegaConf.to_container(cfg.data, resolve=True)
    motions = build_dataset(data["kind"], **data["options"])
    train, test = _split(cfg, motions)
    held_out = sorted(test, key=lambda m: m.name)  # the real-camera protocol cuts all of them into clips
    test = held_out[: int(cfg.max_cases)]
    test = [m.slice(0, int(cfg.max_frames)) for m in test if m.num_frames >= 11]
    print(f"train: {len(train)} motions; test: {len(test)} motions ({cfg.split} split)", file=sys.stderr)
    prior = _fit(train, OmegaConf.to_container(cfg.prior, resolve=True), float(cfg.fps))
    if cfg.protocol == "real_camera":
        results, table = evaluate_real_camera(cfg, train, held_out, prior, writer)
        print(table)
        atomic_write(cfg.table, lambda tmp: Path(tmp).write_text(table + "\n"))
        if writer is not None:
            writer.add_text("evaluation/real_camera", table, 0)
            for variant, ms in results.items():
                for name, s in ms.items():
                    for field in ("p_mpjpe", "p_mpjpe_known_focal", "wa_mpjpe", "w_mpjpe", "rte", "pitch_error",
                                  "focal_error", "bone_ratio", "fps"):
                        value = getattr(s, field)
                        if value == value:
                            writer.add_scalar(f"real_camera/{field}/{variant}/{name}", value, 0)
        print(f"table: {cfg.table}")
        return results
    if cfg.protocol != "orthographic":
        raise ValueError(f"protocol must be orthographic or real_camera; got {cfg.protocol!r}")
    methods = _methods(cfg, train, prior)
    results: dict = {}
    for v_i, variant in enumerate(cfg.variants):
        rng = np.random.default_rng(int(cfg.seed) + 1000 * v_i)
        cases = [render_case(m, variant, rng) for m in test]
        results[variant] = {}
        for name, lift in methods.items():
            t0 = time.perf_counter()
            preds = [lift(c.points2d) for c in cases]
            results[variant][name] = score(preds, cases, time.perf_counter() - t0)
            if cfg.progress:
                print(f"{variant:<12} {name:<18} P-MPJPE {results[variant][name].p_mpjpe:7.1f} mm", file=sys.stderr)
    table = f"{provenance()}\n\n" + markdown_table(results)
    print(table)
    atomic_write(cfg.table, lambda tmp: Path(tmp).write_text(table + "\n"))
    if writer is not None:
        writer.add_text("evaluation", table, 0)
        for variant, ms in results.items():
            for name, s in ms.items():
                for field in ("mpjpe", "p_mpjpe", "accel", "skating", "bone_std", "flips", "coverage", "fps"):
                    value = getattr(s, field)
                    if value == value:  # not NaN
                        writer.add_scalar(f"{field}/{variant}/{name}", value, 0)
    print(f"table: {cfg.table}")
    return results


@hydra.main(version_base="1.3", config_path=CONFIGS, config_name="evaluate")
def main(cfg: DictConfig) -> None:
    writer = None
    if cfg.logger.kind == "tensorboard":
        from torch.utils.tensorboard import SummaryWriter

        writer = SummaryWriter(log_dir=str(cfg.logger.log_dir))
    try:
        evaluate(cfg, writer)
    finally:
        if writer is not None:
            writer.close()


if __name__ == "__main__":
    main()
