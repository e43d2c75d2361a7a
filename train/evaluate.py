"""Evaluate reconstruct() against baselines on held-out motion: ``python train/evaluate.py data=cmu``.

Every held-out motion is rendered at a random camera (yaw 0-360 deg, scale, translation) in five
variants (clean, 2 px noise, 20 % missing in runs, 5 % outliers, all three); the table of
metrics is printed, written to TensorBoard and to a markdown file.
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


def evaluate(cfg: DictConfig, writer=None) -> dict:
    """Run the evaluation of ``cfg``; returns ``results[variant][method] -> Scores``."""
    data = OmegaConf.to_container(cfg.data, resolve=True)
    motions = build_dataset(data["kind"], **data["options"])
    train, test = _split(cfg, motions)
    test = sorted(test, key=lambda m: m.name)[: int(cfg.max_cases)]
    test = [m.slice(0, int(cfg.max_frames)) for m in test if m.num_frames >= 11]
    print(f"train: {len(train)} motions; test: {len(test)} motions ({cfg.split} split)", file=sys.stderr)
    prior = _fit(train, OmegaConf.to_container(cfg.prior, resolve=True), float(cfg.fps))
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
    table = markdown_table(results)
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
