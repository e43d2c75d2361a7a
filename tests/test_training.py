"""A tiny end-to-end training run through train/fit_prior.py's plain function."""

import importlib.util
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir

from motionprior import SnippetPrior

ROOT = Path(__file__).resolve().parent.parent


def _fit_prior_module():
    spec = importlib.util.spec_from_file_location("fit_prior_script", ROOT / "train" / "fit_prior.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _tags(logdir: Path) -> dict:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    files = list(logdir.rglob("events.out.tfevents.*"))
    assert files, f"no TensorBoard event file under {logdir}"
    ea = EventAccumulator(str(files[0]), size_guidance={"images": 0, "scalars": 0})
    ea.Reload()
    return ea.Tags()


def test_tiny_training_run_writes_checkpoint_and_tensorboard(tmp_path, capsys):
    mod = _fit_prior_module()
    with initialize_config_dir(config_dir=str(ROOT / "configs"), version_base="1.3"):
        cfg = compose(config_name="fit_prior", overrides=[
            "prior=tiny", f"checkpoint={tmp_path}/out/prior.pt", f"logger.log_dir={tmp_path}/tb",
            "data.options.num_subjects=4", "data.options.motions_per_subject=3",
            "data.options.num_frames=60", "progress=false",
        ])
    result = mod.fit_prior(cfg)
    out = capsys.readouterr().out
    assert "log-likelihood per snippet" in out and "checkpoint:" in out
    prior = SnippetPrior.load(tmp_path / "out" / "prior.pt")
    assert prior.num_components == 4 and prior.rank == 10 and prior.layout.fps == 30.0
    assert prior.meta["val_subjects"] and prior.meta["config"]["prior"]["num_components"] == 4
    assert np.isfinite(result.val_log_likelihood) and result.num_val > 0
    tags = _tags(tmp_path / "tb")
    for t in ["log_likelihood/train_per_snippet", "log_likelihood/val_per_snippet", "clusters/size"]:
        assert t in tags["scalars"], t
    for t in ["components/mean_snippets", "samples/prior", "spectra/singular_values", "clusters/sizes"]:
        assert t in tags["images"], t
    assert "clusters/sizes" in tags["histograms"]
