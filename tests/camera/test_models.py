"""The camera models' validation and the fitted camera's world frame."""

import math

import pytest
import torch

import motionprior as mp
from motionprior.camera import FittedCamera, OrthographicCamera, PinholeCamera, world_to_camera


def test_pinhole_defaults_the_principal_point_to_the_image_centre():
    cam = PinholeCamera((1280, 720))
    assert cam.center == (640.0, 360.0) and cam.focal is None and cam.pitch is None
    assert math.isclose(cam.focal_guess, math.hypot(1280, 720))
    assert PinholeCamera((1280, 720), focal=1000, center=(600, 350)).center == (600.0, 350.0)


@pytest.mark.parametrize("kwargs,match", [
    (dict(image_size=(0, 720)), "image_size"),
    (dict(image_size=(1280,)), "image_size"),
    (dict(image_size=(1280, 720), focal=0.0), "focal"),
    (dict(image_size=(1280, 720), focal=float("nan")), "focal"),
    (dict(image_size=(1280, 720), focal=-3), "focal"),
    (dict(image_size=(1280, 720), pitch=2.0), "pitch"),
    (dict(image_size=(1280, 720), roll=-1.7), "roll"),
    (dict(image_size=(1280, 720), center=(1.0, float("inf"))), "center"),
])
def test_bad_cameras_are_refused_with_the_value(kwargs, match):
    with pytest.raises(mp.MotionPriorError, match=match):
        PinholeCamera(**kwargs)


def test_from_fov_and_its_bad_input():
    assert round(PinholeCamera.from_fov((1920, 1080), 90.0).focal) == 960
    with pytest.raises(mp.MotionPriorError, match="fov_deg"):
        PinholeCamera.from_fov((1920, 1080), 180.0)
    with pytest.raises(mp.MotionPriorError, match="axis"):
        PinholeCamera.from_fov((1920, 1080), 60.0, axis="sideways")


def test_orthographic_camera_checks_its_tilt():
    assert OrthographicCamera().pitch is None
    with pytest.raises(mp.MotionPriorError, match="pitch"):
        OrthographicCamera(pitch=math.pi)


def test_fitted_camera_maps_world_and_camera_both_ways():
    cam = FittedCamera("pinhole", 0.3, -0.05, 1500.0, (960.0, 540.0), (1920, 1080), 1.6)
    X = torch.randn(7, 3, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    torch.testing.assert_close(cam.to_world(cam.to_camera(X)), X)
    # the lens is at (0, height, 0) and the rotation is the tilt's
    torch.testing.assert_close(cam.to_camera(cam.position[None])[0], torch.zeros(3, dtype=torch.float64))
    torch.testing.assert_close(cam.rotation, world_to_camera(torch.zeros((), dtype=torch.float64), 0.3, -0.05))
    torch.testing.assert_close(cam.to_camera(X), X @ cam.rotation.T + cam.translation)
    assert cam.as_dict()["height_m"] == 1.6 and abs(cam.as_dict()["pitch_deg"] - math.degrees(0.3)) < 1e-12
