"""Reconstruction's world frame and BVH export."""

import numpy as np
import torch

import motionprior as mp
from motionprior.camera import project
from motionprior.skeleton import JOINT_INDEX
from motionprior.synth import generate_motion

F64 = torch.float64


def _up_angle(world: torch.Tensor) -> float:
    """Mean angle (degrees) between the pelvis-to-neck direction and world +Y."""
    d = world[:, JOINT_INDEX["neck"]] - world[:, JOINT_INDEX["pelvis"]]
    cos = d[:, 1] / d.norm(dim=-1)
    return float(torch.rad2deg(torch.arccos(cos.clamp(-1, 1))).mean())


def test_world_joints_undo_a_known_camera_pitch(synth):
    prior, _, _ = synth
    pitch = 0.35  # the camera looks 20 degrees down
    walk = torch.as_tensor(generate_motion("walk", rng=np.random.default_rng(3), num_frames=40).joints, dtype=F64)
    y = project(walk, torch.tensor(0.8, dtype=F64), torch.tensor(150.0, dtype=F64),
                torch.tensor([320.0, 240.0], dtype=F64), pitch)
    res = mp.reconstruct(y, prior, pitch=pitch, ground_contact=False)
    level = res.world_joints()
    assert level.dtype == F64 and level.shape == (40, 20, 3)
    tilted = mp.reconstruct(y, prior, pitch=pitch, ground_contact=False)
    assert tilted.camera.pitch == pitch and tilted.camera.model == "orthographic"
    tilted.camera = mp.FittedCamera("orthographic", 0.0, 0.0)  # the same joints read as from a level camera
    truth = _up_angle(walk)
    assert abs(_up_angle(level) - truth) < 5.0
    assert abs(_up_angle(tilted.world_joints()) - truth) > 12.0


def test_save_bvh_reads_back_as_the_rigid_world_motion(synth, tmp_path):
    prior, _, _ = synth
    walk = generate_motion("walk", rng=np.random.default_rng(4), num_frames=30).joints
    y = project(torch.as_tensor(walk, dtype=F64), torch.tensor(2.0, dtype=F64), torch.tensor(120.0, dtype=F64),
                torch.tensor([300.0, 200.0], dtype=F64))
    res = mp.reconstruct(y, prior)
    rigid = res.save_bvh(tmp_path / "lift.bvh")
    back = mp.load_motion(tmp_path / "lift.bvh", fps="native")
    assert back.joints.shape == (30, 20, 3) and abs(back.fps - res.fps) < 1e-6
    assert np.abs(back.joints - rigid).max() < 1e-4
    # the skeleton keeps the lift's pose: within the bone-length fix of its world joints
    assert np.abs(rigid - res.world_joints().numpy()).max() < 0.05
    assert list(tmp_path.iterdir()) == [tmp_path / "lift.bvh"]  # no temporary file left
