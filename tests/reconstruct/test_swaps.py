"""Left/right label swaps of a 2D detector: found on a rendered walk, undone, and left alone where there are none."""

import numpy as np
import pytest
import torch

import motionprior as mp
from motionprior import JOINT_NAMES, LR_SWAP
from motionprior.camera import project
from motionprior.reconstruct.swaps import LIMB_GROUPS, find_swaps, relabel, undo_swaps
from motionprior.synth import generate_motion


@pytest.fixture(scope="module")
def walk2d():
    """A walk seen at 60° from its travel, 300 px tall: ``(T, 20, 2)`` pixels."""
    m = generate_motion("walk", num_frames=120, rng=np.random.default_rng(3))
    pts = project(torch.as_tensor(m.joints).double(), torch.tensor(1.05).double(), torch.tensor(180.0).double(),
                  torch.tensor([320.0, 240.0]).double())
    return pts.numpy()


def _swap(points, group, frames):
    idx = [JOINT_NAMES.index(n) for n in LIMB_GROUPS[group]]
    out = points.copy()
    out[np.ix_(frames, idx)] = points[np.ix_(frames, [LR_SWAP[j] for j in idx])]
    return out


def test_no_swap_is_found_in_a_clean_walk(walk2d):
    found = find_swaps(walk2d)
    assert not found["arms"].any() and not found["legs"].any()


@pytest.mark.parametrize("group", ["legs", "arms"])
def test_runs_of_swapped_frames_are_found_and_undone(walk2d, group):
    mask = np.zeros(len(walk2d), dtype=bool)
    mask[[*range(10, 13), *range(50, 56), *range(90, 91)]] = True
    swapped = _swap(walk2d, group, mask)
    found = find_swaps(swapped)
    other = "arms" if group == "legs" else "legs"
    assert np.array_equal(found[group], mask) and not found[other].any()
    fixed, conf, _ = undo_swaps(swapped, np.tile(np.arange(20.0) / 20, (len(walk2d), 1)))
    np.testing.assert_allclose(fixed, walk2d)
    l_knee, r_knee = JOINT_NAMES.index("l_knee"), JOINT_NAMES.index("r_knee")
    if group == "legs":  # the confidences move with their points
        assert conf[50, l_knee] == pytest.approx(r_knee / 20) and conf[49, l_knee] == pytest.approx(l_knee / 20)


def test_missing_points_never_make_a_swap_free(walk2d):
    rng = np.random.default_rng(0)
    pts = walk2d.copy()
    pts[rng.random(pts.shape[:2]) < 0.3] = np.nan   # 30 % of the points missing, scattered
    found = find_swaps(pts)
    assert not found["arms"].any() and not found["legs"].any()


def test_relabel_is_its_own_inverse(walk2d):
    swaps = {"arms": np.arange(len(walk2d)) % 3 == 0, "legs": np.arange(len(walk2d)) % 5 == 0}
    np.testing.assert_allclose(relabel(relabel(walk2d, swaps), swaps), walk2d)


def test_the_lift_of_swapped_keypoints_matches_the_clean_one(walk2d):
    motions = mp.synth.generate_dataset(num_subjects=4, motions_per_subject=3, num_frames=90, kinds=["walk"], seed=2)
    x = mp.snippets_from_motions(motions, 11, 2, mirror=True)
    prior = mp.SnippetPrior(mp.PriorConfig(num_components=4, rank=20, kmeans_restarts=1)).fit(x)
    mask = np.zeros(len(walk2d), dtype=bool)
    mask[40:46] = True
    kp = lambda p: mp.io.keypoints2d.Keypoints2D(p.astype(np.float32), np.ones(p.shape[:2], np.float32), None, None,
                                                  30.0, "mem")
    clean = mp.lift_keypoints(kp(walk2d), prior, solver={"sigma": 2.0})
    undone = mp.lift_keypoints(kp(_swap(walk2d, "legs", mask)), prior, solver={"sigma": 2.0})
    as_given = mp.lift_keypoints(kp(_swap(walk2d, "legs", mask)), prior, solver={"sigma": 2.0}, undo_swaps=False)
    assert np.array_equal(undone.swaps["legs"], mask) and not as_given.swaps["legs"].any()
    assert torch.allclose(undone.reconstruction.joints3d, clean.reconstruction.joints3d, atol=1e-5)
    gap = (as_given.reconstruction.joints3d - clean.reconstruction.joints3d).norm(dim=-1)[40:46].mean()
    assert gap > 0.02, float(gap)   # as given, the swapped legs move the lift by centimetres
