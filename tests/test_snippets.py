import math

import numpy as np
import pytest
import torch

from motionprior import Motion, MotionPriorError, make_snippets, mirror_snippets
from motionprior.skeleton import JOINT_INDEX
from motionprior.snippets import canonicalize, snippet_joints

P, LH, RH = JOINT_INDEX["pelvis"], JOINT_INDEX["l_hip"], JOINT_INDEX["r_hip"]


def toy_motion(T=30, heading=0.7, seed=0):
    """A body facing ``heading`` (radians from +Z about Y) drifting forward, with noise."""
    rng = np.random.default_rng(seed)
    base = rng.normal(scale=0.3, size=(20, 3))
    base[LH] = [0.15, 0.9, 0.0]
    base[RH] = [-0.15, 0.9, 0.0]
    base[JOINT_INDEX["l_shoulder"]] = [0.2, 1.4, 0.0]
    base[JOINT_INDEX["r_shoulder"]] = [-0.2, 1.4, 0.0]
    base[P] = [0.0, 0.95, 0.0]
    t = np.arange(T)[:, None, None]
    frames = base[None] + 0.01 * rng.normal(size=(T, 20, 3)) + np.array([0, 0, 0.04]) * t
    c, s = math.cos(heading), math.sin(heading)
    R = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return Motion((frames @ R.T + np.array([3.0, 0.0, -2.0])).astype(np.float32), fps=30.0)


def test_count_and_layout():
    m = toy_motion(T=30)
    x = make_snippets(m, length=11, stride=2)
    assert x.shape == ((30 - 11) // 2 + 1, 11 * 20 * 3)
    # element (t*J + j)*3 + c is coordinate c of joint j in frame t (up to the canonical transform)
    j = snippet_joints(x, 11)
    assert j.shape == (10, 11, 20, 3)
    torch.testing.assert_close(j[:, :, :, 1], torch.stack([torch.as_tensor(m.joints[s:s + 11, :, 1]) for s in range(0, 20, 2)]))


def test_canonical_frame_removes_position_and_heading():
    a = make_snippets(toy_motion(heading=0.0), stride=3)
    b = make_snippets(toy_motion(heading=2.5), stride=3)
    torch.testing.assert_close(a, b, atol=1e-4, rtol=0)
    mid = snippet_joints(a)[:, 5]
    torch.testing.assert_close(mid[:, P, [0, 2]], torch.zeros(len(a), 2), atol=1e-5, rtol=0)
    # left hip at +X, and the body moves forward (+Z) in the canonical frame
    assert (mid[:, LH, 0] > mid[:, RH, 0]).all()
    j = snippet_joints(a)
    assert (j[:, -1, P, 2] > j[:, 0, P, 2]).all()


def test_mirror_is_an_involution_and_stays_canonical():
    x = make_snippets(toy_motion(), stride=4)
    m = mirror_snippets(x)
    torch.testing.assert_close(mirror_snippets(m), x)
    jm = snippet_joints(m)
    assert (jm[:, 5, LH, 0] > jm[:, 5, RH, 0]).all()
    # mirroring a motion then cutting equals cutting then mirroring
    x2 = make_snippets(toy_motion().mirrored(), stride=4)
    torch.testing.assert_close(x2, m, atol=1e-5, rtol=0)
    assert make_snippets(toy_motion(), stride=4, mirror=True).shape[0] == 2 * x.shape[0]


def test_short_motion_and_bad_input():
    assert make_snippets(torch.zeros(5, 20, 3)).shape == (0, 660)
    with pytest.raises(MotionPriorError, match=r"\(T, 20, 3\)"):
        make_snippets(torch.zeros(15, 19, 3))
    with pytest.raises(MotionPriorError, match="stride"):
        make_snippets(torch.zeros(15, 20, 3), stride=0)


def test_canonicalize_returns_inverse_transform():
    w = torch.as_tensor(toy_motion(heading=1.1).joints[:11]).double()[None]
    c, R, off = canonicalize(w)
    back = torch.einsum("nji,nlkj->nlki", R, c) + off[:, None, None]
    torch.testing.assert_close(back, w)
    torch.testing.assert_close(R @ R.transpose(1, 2), torch.eye(3, dtype=torch.float64)[None])
    assert torch.det(R[0]) > 0
