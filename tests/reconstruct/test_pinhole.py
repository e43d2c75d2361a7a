"""reconstruct() with a pinhole camera: absolute depth, the fitted camera, the world frame, size."""

import math

import numpy as np
import pytest
import torch

import motionprior as mp
from motionprior.evaluation.real_camera import render_camera_case
from motionprior.reconstruct.perspective import reprojection_px, standing_height
from motionprior.skeleton import JOINT_INDEX
from motionprior.synth import generate_motion

F64 = torch.float64


@pytest.fixture(scope="module")
def case():
    m = generate_motion("walk", num_frames=60, rng=np.random.default_rng(11))
    return render_camera_case(m, "p_clean", np.random.default_rng(3))


def _known(case, **fields):
    c = case.camera
    return mp.PinholeCamera(c.image_size, focal=c.focal, center=c.center, pitch=c.pitch, roll=c.roll, **fields)


def _upright_deg(world):
    d = world[:, JOINT_INDEX["neck"]] - world[:, JOINT_INDEX["pelvis"]]
    return float(torch.rad2deg(torch.arccos((d[:, 1] / d.norm(dim=-1)).clamp(-1, 1))).mean())


def test_known_camera_gives_absolute_depth_and_a_world_on_the_floor(synth_prior, case):
    res = mp.reconstruct(case.points2d, synth_prior, camera=_known(case))
    j = res.joints3d.double()
    assert (j[..., 2] > 0).all()
    cam = res.camera
    assert cam.model == "pinhole" and cam.estimated == ()
    assert cam.focal == case.camera.focal and cam.pitch == case.camera.pitch and cam.center == case.camera.center
    # the world frame is the camera frame moved by exactly the fitted camera
    world = res.world_joints()
    torch.testing.assert_close(world, (j - cam.translation) @ cam.rotation)
    # depth within a tenth of the truth's, the lens's height within 0.3 m, the body upright
    assert abs(float(j[:, 0, 2].mean()) / float(case.truth[:, 0, 2].mean()) - 1) < 0.1
    assert abs(cam.height - case.camera.height) < 0.3
    assert _upright_deg(world) < _upright_deg(case.world) + 8.0
    feet = world[:, [JOINT_INDEX["l_toe"], JOINT_INDEX["r_toe"]], 1]
    assert abs(float(feet.min(1).values.median())) < 0.15          # standing on y = 0
    # it reprojects onto its 2D and beats a flat body
    assert float(reprojection_px(j, case.points2d, cam.focal, cam.center).median()) < 8.0
    flat = case.truth.clone()
    flat[..., 2] = flat[:, :1, 2]
    assert float(mp.metrics.p_mpjpe(j, case.truth)) < 0.8 * float(mp.metrics.p_mpjpe(flat, case.truth))


def test_subject_height_sets_the_size_and_keeps_the_image(synth_prior, case):
    free = mp.reconstruct(case.points2d, synth_prior, camera=_known(case))
    tall = mp.reconstruct(case.points2d, synth_prior, camera=_known(case), subject_height=1.95)
    assert abs(standing_height(tall.joints3d) - 1.95) < 0.02
    c = tall.camera
    a = reprojection_px(free.joints3d, case.points2d, c.focal, c.center)
    b = reprojection_px(tall.joints3d, case.points2d, c.focal, c.center)
    torch.testing.assert_close(a, b, atol=1e-3, rtol=1e-3)          # scaled about the lens
    assert tall.camera.height > free.camera.height


def test_estimated_camera_is_reported(synth_prior, case):
    cam = mp.PinholeCamera(case.camera.image_size)
    res = mp.reconstruct(case.points2d, synth_prior, camera=cam)
    c = res.camera
    assert set(c.estimated) == {"pitch", "roll", "focal"}
    assert 0.4 * cam.focal_guess < c.focal < 2.5 * cam.focal_guess
    assert abs(c.pitch) < math.radians(60) and abs(c.roll) < math.radians(30) and math.isfinite(c.height)
    assert (res.joints3d[..., 2] > 0).all()
    # a known tilt is kept, the focal length alone estimated
    half = mp.reconstruct(case.points2d, synth_prior, camera=mp.PinholeCamera(
        case.camera.image_size, pitch=0.1, roll=0.0))
    assert half.camera.pitch == 0.1 and half.camera.roll == 0.0 and half.camera.estimated == ("focal",)


def test_other_frame_rates_and_short_inputs(synth_prior, case):
    res = mp.reconstruct(case.points2d[:7], synth_prior, camera=_known(case))
    assert res.joints3d.shape == (7, 20, 3) and (res.joints3d[..., 2] > 0).all()
    fast = mp.reconstruct(case.points2d, synth_prior, camera=_known(case), fps=60.0)
    assert fast.joints3d.shape == (60, 20, 3) and fast.camera.model == "pinhole" and fast.fps == 60.0


@pytest.mark.parametrize("kwargs,match", [
    (dict(subject_height=3.0), "subject_height"),
    (dict(subject_height=float("nan")), "subject_height"),
    (dict(pitch=0.2), "PinholeCamera\\(pitch"),
])
def test_bad_input_with_a_pinhole_camera(synth_prior, case, kwargs, match):
    with pytest.raises(mp.MotionPriorError, match=match):
        mp.reconstruct(case.points2d, synth_prior, camera=_known(case), **kwargs)


def test_bad_camera_arguments(synth_prior, case):
    with pytest.raises(mp.MotionPriorError, match="subject_height needs a PinholeCamera"):
        mp.reconstruct(case.points2d, synth_prior, subject_height=1.7)
    with pytest.raises(mp.MotionPriorError, match="camera must be"):
        mp.reconstruct(case.points2d, synth_prior, camera="pinhole")
    # an orthographic camera with a tilt is the config's tilt
    a = mp.reconstruct(case.points2d, synth_prior, camera=mp.OrthographicCamera(pitch=0.2))
    b = mp.reconstruct(case.points2d, synth_prior, pitch=0.2)
    torch.testing.assert_close(a.joints3d, b.joints3d)
    assert a.camera.model == "orthographic" and a.camera.pitch == 0.2
