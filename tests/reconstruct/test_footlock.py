"""Foot locking: planted feet stay put, legs keep their lengths, nothing else moves."""

import numpy as np
import pytest
import torch

from motionprior import MotionPriorError
from motionprior.camera import to_camera
from motionprior.reconstruct.contact import skating
from motionprior.reconstruct.footlock import LEG_JOINTS, lock_feet
from motionprior.synth import generate_motion


def _noisy_idle(T=60, noise=0.01, seed=0):
    m = generate_motion("idle", num_frames=T, rng=np.random.default_rng(seed))
    cam = to_camera(torch.as_tensor(m.joints, dtype=torch.float64), torch.tensor(0.7, dtype=torch.float64))
    g = torch.Generator().manual_seed(seed)
    return cam + noise * torch.randn(cam.shape, generator=g, dtype=torch.float64)


def _length(x, a, b):
    return (x[:, a] - x[:, b]).norm(dim=-1)


def test_locked_feet_stop_skating_and_keep_leg_lengths():
    x = _noisy_idle()
    contacts = torch.ones(60, 2, dtype=torch.bool)
    out = lock_feet(x, contacts, 30.0)
    assert skating(out, contacts, 30.0) < 1e-9 < skating(x, contacts, 30.0)
    for hip, knee, ankle, toe in LEG_JOINTS:
        torch.testing.assert_close(_length(out, hip, knee), _length(x, hip, knee))
        # exact where the new ankle is within reach; a stretched straight leg gives way by < 0.1 mm
        torch.testing.assert_close(_length(out, knee, ankle), _length(x, knee, ankle), atol=1e-4, rtol=0)
        torch.testing.assert_close(out[:, toe] - out[:, ankle], x[:, toe] - x[:, ankle])  # rigid foot
    moved = (out - x).abs().amax(dim=(0, 2)) > 0
    legs = {j for leg in LEG_JOINTS for j in leg[1:]}
    assert {int(i) for i in moved.nonzero().flatten()} <= legs
    # the feet keep their height: only the ground plane moves
    torch.testing.assert_close(out[:, [14, 15, 18, 19], 1], x[:, [14, 15, 18, 19], 1])


def test_no_contacts_change_nothing_and_the_edges_fade():
    x = _noisy_idle()
    none = torch.zeros(60, 2, dtype=torch.bool)
    assert torch.equal(lock_feet(x, none, 30.0), x)
    contacts = none.clone()
    contacts[20:40, 0] = True
    out = lock_feet(x, contacts, 30.0, blend=3)
    shift = (out[:, 14] - x[:, 14]).norm(dim=-1)
    assert shift[:17].max() == 0 and shift[43:].max() == 0 and shift[20:40].max() > 0
    inside = (out[:, 14] - x[:, 14])[20]
    torch.testing.assert_close(out[19, 14] - x[19, 14], 0.75 * inside)  # fading out before the run
    assert torch.equal(out[:, [18, 19]], x[:, [18, 19]])  # the other foot was never planted


@pytest.mark.parametrize("blend", [-1, 1.5, True])
def test_bad_blend_raises(blend):
    x = _noisy_idle(T=12)
    with pytest.raises(MotionPriorError, match="blend"):
        lock_feet(x, torch.ones(12, 2, dtype=torch.bool), 30.0, blend=blend)


def test_reconstruct_config_checks_the_contact_and_locking_options():
    from motionprior.reconstruct import ReconstructConfig

    with pytest.raises(MotionPriorError, match="contact_speed_smooth"):
        ReconstructConfig(contact_speed_smooth=-0.1)
    with pytest.raises(MotionPriorError, match="lock_blend"):
        ReconstructConfig(lock_blend=2.5)
