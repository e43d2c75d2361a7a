import os
from pathlib import Path

import pytest
import torch


def data_root() -> Path:
    """The real-data folder from MOTIONPRIOR_DATA, or skip the test with the reason."""
    root = os.environ.get("MOTIONPRIOR_DATA")
    if not root:
        pytest.skip("MOTIONPRIOR_DATA is not set; real-data tests need it (e.g. MOTIONPRIOR_DATA=../shared)")
    path = Path(root)
    if not (path / "mocap").is_dir():
        pytest.skip(f"MOTIONPRIOR_DATA={root} has no mocap/ folder")
    return path


@pytest.fixture(scope="session")
def shared_data() -> Path:
    return data_root()


#: The JHMDB clip in $MOTIONPRIOR_DATA/video/jhmdb_goalkeeping (its file stem).
JHMDB_CLIP = "Goal_Keeping_Tips_catch_f_cm_np1_fr_med_2"


@pytest.fixture(scope="session")
def jhmdb_clip(shared_data) -> Path:
    """The JHMDB goalkeeping folder (video, frames, annotations, pseudo-labels), or skip."""
    folder = shared_data / "video" / "jhmdb_goalkeeping"
    if not folder.is_dir():
        pytest.skip(f"{folder} is missing (MOTIONPRIOR_DATA has no video/jhmdb_goalkeeping)")
    return folder


@pytest.fixture(scope="module")
def one_thread():
    """One torch thread for a module of small-matrix tests (faster, and it does not fight a busy
    machine); the count is restored after the module."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
