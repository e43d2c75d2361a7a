"""Pinhole geometry: rays, virtual views, and the depth correction that keeps the E-step linear."""

import math

import pytest
import torch

from motionprior.camera import focal_from_fov, fov_from_focal, perspective_project, rays, tilt_matrix, to_camera
from motionprior.camera.pinhole import (WindowViews, depth_ratios, look_at, origin_depth, undo_perspective,
                                       view_points)

F64 = torch.float64


def test_rays_and_projection_invert_each_other():
    g = torch.Generator().manual_seed(0)
    X = torch.randn(50, 3, generator=g, dtype=F64) + torch.tensor([0.0, 0.0, 6.0], dtype=F64)
    uv = perspective_project(X, 1500.0, (960.0, 540.0))
    torch.testing.assert_close(rays(uv, 1500.0, (960.0, 540.0)) * X[:, 2:], X)


@pytest.mark.parametrize("d", [(0.0, 0.0, 1.0), (0.4, -0.3, 1.0), (-1.0, 0.5, 0.2)])
def test_look_at_turns_the_direction_onto_the_axis(d):
    d = torch.tensor(d, dtype=F64)
    V = look_at(d)
    torch.testing.assert_close(V @ V.T, torch.eye(3, dtype=F64))
    assert abs(float(torch.det(V)) - 1.0) < 1e-12
    torch.testing.assert_close(V @ d, torch.tensor([0.0, 0.0, float(d.norm())], dtype=F64))


def test_straight_ahead_is_the_identity_view():
    torch.testing.assert_close(look_at(torch.tensor([0.0, 0.0, 2.0], dtype=F64)), torch.eye(3, dtype=F64))


def test_undo_perspective_makes_the_pinhole_render_orthographic():
    """For the snippet's own depths the corrected view points are exactly the orthographic
    render at the scale f / Z_c, Z_c the depth of the snippet's centroid (the closed form of the
    E-step), and the origin's depth follows from that scale."""
    g = torch.Generator().manual_seed(1)
    B, P, f = 3, 40, 1200.0
    x = 0.4 * torch.randn(B, P, 3, generator=g, dtype=F64)
    theta = torch.tensor([0.3, 2.0, -1.0], dtype=F64)
    tilt = tilt_matrix(torch.tensor([0.2, -0.1, 0.4], dtype=F64), torch.tensor([0.05, 0.0, -0.1], dtype=F64), dtype=F64)
    t = torch.tensor([[0.2, -0.1, 4.0], [-0.5, 0.3, 6.0], [0.0, 0.0, 2.5]], dtype=F64)
    rel = to_camera(x, theta, tilt=tilt)
    cam = rel + t[:, None]
    y = f * cam[..., :2] / cam[..., 2:]                       # the view's pixels, principal point 0
    zc = cam[..., 2].mean(-1)
    s = f / zc
    v = f * t[:, :2] / zc[:, None]
    ortho = s[:, None, None] * rel[..., :2] + v[:, None]
    torch.testing.assert_close(undo_perspective(y, x, theta, s, f, tilt=tilt), ortho)
    torch.testing.assert_close(depth_ratios(x, theta, s, f, tilt=tilt), cam[..., 2] / zc[:, None])
    torch.testing.assert_close(origin_depth(x, theta, s, f, tilt=tilt), t[:, 2])


def test_window_views_centre_each_window():
    """A body off the image centre is at the centre of its window's view, whose tilt is the
    view's rotation times the camera's."""
    g = torch.Generator().manual_seed(2)
    body = 0.3 * torch.randn(11 * 20, 3, generator=g, dtype=F64)
    f, c = 1000.0, (960.0, 540.0)
    offsets = torch.tensor([[1.5, 0.5, 5.0], [-2.0, -0.5, 6.0]], dtype=F64)
    X = body[None] + offsets[:, None]
    y = perspective_project(X, f, c)
    m = torch.ones(2, 11 * 20, dtype=torch.bool)
    cam_tilt = tilt_matrix(0.2, 0.0, dtype=F64)
    views = WindowViews.of(y, m, f, c, cam_tilt, 11)
    assert views.points.mean(1).abs().max() < 15.0          # pixels, against a body ~100 px wide
    torch.testing.assert_close(views.tilt, views.rotation @ cam_tilt)
    # the view of a window is the image it would have from the camera turned to face it
    torch.testing.assert_close(view_points(y, f, c, views.rotation),
                               f * (X @ views.rotation.transpose(-1, -2))[..., :2] / (X @ views.rotation.transpose(-1, -2))[..., 2:])


def test_fields_of_view_and_focal_lengths():
    assert round(focal_from_fov(90.0, (1920, 1080))) == 960
    assert abs(fov_from_focal(focal_from_fov(40.0, (1280, 720), "diagonal"), (1280, 720), "diagonal") - 40.0) < 1e-9
    assert math.isclose(focal_from_fov(60.0, (640, 480), "vertical"), 240.0 / math.tan(math.radians(30.0)))
