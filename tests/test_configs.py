"""Every Hydra config composes and resolves."""

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
GROUPS = {g.name: sorted(p.stem for p in g.glob("*.yaml")) for g in CONFIGS.iterdir() if g.is_dir()}
PRIMARY = sorted(p.stem for p in CONFIGS.glob("*.yaml"))


def test_groups_exist():
    assert {"data", "prior", "logger", "reconstruct", "tracker"} <= set(GROUPS)
    assert {"fit_prior", "evaluate", "track"} <= set(PRIMARY)


@pytest.mark.parametrize("option", GROUPS["tracker"])
def test_tracker_configs_build_the_dataclass(option):
    from motionprior.tracker import TrackerConfig

    with initialize_config_dir(config_dir=str(CONFIGS / "tracker"), version_base="1.3"):
        cfg = compose(config_name=option)
    TrackerConfig(**OmegaConf.to_container(cfg, resolve=True))


@pytest.mark.parametrize("option", GROUPS["reconstruct"])
def test_reconstruct_configs_build_the_dataclass(option):
    from motionprior.reconstruct import ReconstructConfig

    with initialize_config_dir(config_dir=str(CONFIGS / "reconstruct"), version_base="1.3"):
        cfg = compose(config_name=option)
    ReconstructConfig(**OmegaConf.to_container(cfg, resolve=True))


@pytest.mark.parametrize("primary", PRIMARY)
@pytest.mark.parametrize("group,option", [(g, o) for g, opts in GROUPS.items() for o in opts])
def test_every_config_composes(primary, group, option, monkeypatch, tmp_path):
    monkeypatch.setenv("MOTIONPRIOR_DATA", str(tmp_path))
    with initialize_config_dir(config_dir=str(CONFIGS), version_base="1.3"):
        base = compose(config_name=primary)
        if group not in base:
            pytest.skip(f"{primary} does not use the {group}/ group")
        overrides = [f"{group}={option}", f"logger.log_dir={tmp_path}/tb"]
        for key, value in (("checkpoint", f"{tmp_path}/p.pt"), ("table", f"{tmp_path}/t.md"), ("out", f"{tmp_path}/o")):
            if key in base:
                overrides.append(f"{key}={value}")
        if group == "data" and option == "folder":
            overrides.append(f"data.options.root={tmp_path}")
        if group == "logger" and option == "none":
            overrides.remove(f"logger.log_dir={tmp_path}/tb")
        cfg = compose(config_name=primary, overrides=overrides)
        resolved = OmegaConf.to_container(cfg, resolve=True, throw_on_missing=True)
    assert resolved[group] is not None
    if group == "data":
        assert resolved["data"]["kind"] in ("synthetic", "folder")
        if option == "cmu":
            assert resolved["data"]["options"]["root"] == f"{tmp_path}/mocap/cmu"
    if group == "prior":
        from motionprior.prior import PriorConfig

        p = dict(resolved["prior"])
        snippets = p.pop("snippets")
        PriorConfig(**p)
        assert snippets["length"] >= 1


@pytest.mark.parametrize("group,cls", [("tracker", "motionprior.tracker.TrackerConfig"),
                                       ("reconstruct", "motionprior.reconstruct.ReconstructConfig")])
def test_default_yaml_matches_the_dataclass_defaults(group, cls):
    import importlib

    module, name = cls.rsplit(".", 1)
    config = getattr(importlib.import_module(module), name)
    with initialize_config_dir(config_dir=str(CONFIGS / group), version_base="1.3"):
        cfg = OmegaConf.to_container(compose(config_name="default"), resolve=True)
    assert config(**cfg) == config(), f"configs/{group}/default.yaml drifted from the dataclass defaults"


def test_cmu_data_config_matches_the_packaged_constants():
    # configs/ is not installed with the package, so datasets.load_cmu keeps its own copy
    from motionprior.datasets import CMU_EXCLUDE, CMU_VAL_SUBJECTS

    cfg = OmegaConf.load(CONFIGS / "data" / "cmu.yaml")
    assert tuple(cfg.options.exclude) == CMU_EXCLUDE
    assert tuple(cfg.val_subjects) == CMU_VAL_SUBJECTS


def test_fast_yaml_matches_the_fast_preset():
    from motionprior.reconstruct import ReconstructConfig

    with initialize_config_dir(config_dir=str(CONFIGS / "reconstruct"), version_base="1.3"):
        cfg = OmegaConf.to_container(compose(config_name="fast"), resolve=True)
    assert ReconstructConfig(**cfg) == ReconstructConfig.fast()
    assert ReconstructConfig.fast() != ReconstructConfig()
