import os
from pathlib import Path

import pytest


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
