"""A tiny run of train/evaluate.py's plain function on the built-in synthetic data."""

import importlib.util
from pathlib import Path

from hydra import compose, initialize_config_dir

ROOT = Path(__file__).resolve().parent.parent


def test_tiny_evaluation_writes_the_table(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("evaluate_script", ROOT / "train" / "evaluate.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    with initialize_config_dir(config_dir=str(ROOT / "configs"), version_base="1.3"):
        cfg = compose(config_name="evaluate", overrides=[
            "prior=tiny", "data.options.num_subjects=4", "data.options.motions_per_subject=3",
            "data.options.num_frames=40", "max_cases=2", "max_frames=30", "variants=[a_clean,d_outliers5]",
            "methods=[ours,flat]", f"table={tmp_path}/eval.md", f"logger.log_dir={tmp_path}/tb", "progress=false",
        ])
    results = mod.evaluate(cfg)
    assert set(results) == {"a_clean", "d_outliers5"}
    ours, flat = results["a_clean"]["ours"], results["a_clean"]["flat"]
    assert ours.p_mpjpe < flat.p_mpjpe  # the prior lifts depth better than none
    text = (tmp_path / "eval.md").read_text()
    assert "| a_clean | ours |" in text and "P-MPJPE" in text
    assert "| d_outliers5 | flat |" in capsys.readouterr().out
