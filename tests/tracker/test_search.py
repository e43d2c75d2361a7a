import numpy as np
import torch

from motionprior.skeleton import JOINT_INDEX
from motionprior.synth import generate_motion
from motionprior.synth.video import render_video
from motionprior.tracker.appearance import TemplateBank
from motionprior.tracker.body import constants_from_points, fit_parameters, body_points
from motionprior.tracker.config import TrackerConfig
from motionprior.tracker.search import LIMB_PARTS, candidate_offsets, limb_candidates, search_limbs
from motionprior.tracker.pyramid import image_pyramid
from motionprior.tracker.track import depth_orders, fit_frame_at

ARM = [JOINT_INDEX[n] for n in ("l_elbow", "l_wrist", "l_hand")]  # the waving arm


def _arm_angle(points, a="l_shoulder", b="l_wrist"):
    d = points[JOINT_INDEX[b]] - points[JOINT_INDEX[a]]
    return float(np.degrees(np.arctan2(d[0], -d[1])))


def _swung_arm():
    """Two frames of a one-arm wave whose waving arm's image angle differs by 35-60 degrees."""
    m = generate_motion("wave_one_arm", num_frames=90, rng=np.random.default_rng(4))
    vid = render_video(m, image_size=(300, 300), body_height_px=240, seed=2)
    ang = np.array([_arm_angle(p) for p in vid.points2d])
    for t0 in range(len(ang)):
        for t1 in range(t0 + 1, len(ang)):
            if 35 <= abs(ang[t1] - ang[t0]) <= 60:
                return vid, t0, t1
    raise AssertionError("no frames with a swung arm")


def test_candidates_offset_only_the_searched_limb():
    off = candidate_offsets(20.0, 1)
    assert off.shape == (9, 2) and torch.equal(off[0], torch.zeros(2))
    p = torch.arange(34.0)
    cand = limb_candidates(p, 1, off)
    changed = (cand != p).any(0).nonzero().flatten().tolist()
    assert changed == [16, 18, 20]  # the right arm's three segment angles
    torch.testing.assert_close(cand[:, 18] - 18, cand[:, 20] - 20)  # the hand turns with the forearm


def test_the_search_finds_a_swung_arm():
    vid, t0, t1 = _swung_arm()
    cfg = TrackerConfig()
    true0 = torch.as_tensor(vid.points2d[t0], dtype=torch.float32)
    true1 = torch.as_tensor(vid.points2d[t1], dtype=torch.float32)
    const = constants_from_points(true0)
    start = fit_parameters(true0, const)
    depth = depth_orders(torch.float32)[0]
    first = fit_frame_at(image_pyramid(vid.frames[t0], 1), const, start, depth, cfg)
    bank = TemplateBank(1)
    bank.add(first.appearance, first.support)
    image = image_pyramid(vid.frames[t1], 1)[0]
    vis = torch.ones(len(first.visibility))
    found = search_limbs(start, const, image, bank.template(0), bank.weight(0), depth, vis, [], cfg, 0)
    err = lambda p: float((body_points(p, const)[ARM] - true1[ARM]).norm(dim=-1).mean())
    assert err(found) < 0.5 * err(start)
    # off, or with the limbs marked poorly visible, the start comes back unchanged
    off = TrackerConfig(limb_search_steps=0)
    assert torch.equal(search_limbs(start, const, image, bank.template(0), bank.weight(0), depth, vis, [], off, 0), start)
    hidden = torch.zeros_like(vis)
    assert torch.equal(search_limbs(start, const, image, bank.template(0), bank.weight(0), depth, hidden, [], cfg, 0), start)
    assert len(LIMB_PARTS) == 4
