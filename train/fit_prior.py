"""Train the snippet prior: ``python train/fit_prior.py data=cmu checkpoint=out/prior.pt``."""

from __future__ import annotations

import sys
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from motionprior.datasets import build_dataset, split_by_subject
from motionprior.prior import PriorConfig
from motionprior.training import SnippetConfig, TrainResult, train_prior

CONFIGS = str(Path(__file__).resolve().parent.parent / "configs")


def fit_prior(cfg: DictConfig) -> TrainResult:
    """Load the data, fit the prior, log to TensorBoard and write the checkpoint."""
    prior_cfg = OmegaConf.to_container(cfg.prior, resolve=True)
    snippet_cfg = SnippetConfig(**prior_cfg.pop("snippets"))
    config = PriorConfig(**prior_cfg)
    data = OmegaConf.to_container(cfg.data, resolve=True)
    motions = build_dataset(data["kind"], **data["options"])
    split = split_by_subject(motions, data.get("val_subjects") or (), data.get("val_fraction", 0.0))
    print(split.summary(), file=sys.stderr)
    writer = None
    if cfg.logger.kind == "tensorboard":
        from torch.utils.tensorboard import SummaryWriter

        writer = SummaryWriter(log_dir=str(cfg.logger.log_dir))
    try:
        result = train_prior(split, config, snippet_cfg, writer=writer, progress=bool(cfg.progress),
                             num_samples=int(cfg.logger.num_samples) or 8,
                             max_figure_components=int(cfg.logger.max_figure_components) or 16)
    finally:
        if writer is not None:
            writer.close()
    meta = {"config": OmegaConf.to_container(cfg, resolve=True),
            "val_subjects": list(split.val_subjects),
            "train_log_likelihood": result.train_log_likelihood,
            "val_log_likelihood": result.val_log_likelihood}
    path = result.prior.save(cfg.checkpoint, meta=meta)
    print(result.summary())
    print(f"checkpoint: {path}")
    if writer is not None:
        print(f"tensorboard: tensorboard --logdir {cfg.logger.log_dir}")
    return result


@hydra.main(version_base="1.3", config_path=CONFIGS, config_name="fit_prior")
def main(cfg: DictConfig) -> None:
    fit_prior(cfg)


if __name__ == "__main__":
    main()
