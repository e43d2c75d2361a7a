import math

import torch

from motionprior.camera import project, projection_matrix, to_camera, world_to_camera


def test_conventions():
    up = torch.tensor([[0.0, 1.0, 0.0]])
    left = torch.tensor([[1.0, 0.0, 0.0]])   # a body facing +Z has its left at +X
    fwd = torch.tensor([[0.0, 0.0, 1.0]])
    zero, s, o = torch.tensor(0.0), torch.tensor(100.0), torch.tensor([10.0, 20.0])
    # up is image-up (smaller v); at theta = 0 the body faces the camera: forward points at it
    assert project(up, zero, s, o).tolist() == [[10.0, -80.0]]
    assert to_camera(fwd, zero)[0, 2] < 0
    # facing the camera, the body's left appears on the image's right
    assert project(left, zero, s, o)[0, 0] > 10.0
    # a quarter turn shows the body's side: forward now maps to image x
    q = project(fwd, torch.tensor(math.pi / 2), s, o)
    assert abs(abs(float(q[0, 0]) - 10.0) - 100.0) < 1e-4


def test_rotations_are_proper_and_linear_part_matches():
    theta = torch.linspace(-3, 3, 7, dtype=torch.float64)
    R = world_to_camera(theta, pitch=0.2, roll=-0.1)
    torch.testing.assert_close(R @ R.transpose(-1, -2), torch.eye(3, dtype=torch.float64).expand(7, 3, 3))
    assert torch.allclose(torch.det(R), torch.ones(7, dtype=torch.float64))
    X = torch.randn(7, 5, 3, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    s = torch.full((7,), 50.0, dtype=torch.float64)
    o = torch.randn(7, 2, dtype=torch.float64, generator=torch.Generator().manual_seed(1))
    P = projection_matrix(theta, s, pitch=0.2, roll=-0.1)
    torch.testing.assert_close(project(X, theta, s, o, pitch=0.2, roll=-0.1), X @ P.transpose(-1, -2) + o[:, None])


def test_gradients_flow_to_camera_parameters():
    X = torch.randn(4, 3, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    theta = torch.tensor(0.3, dtype=torch.float64, requires_grad=True)
    s = torch.tensor(80.0, dtype=torch.float64, requires_grad=True)
    o = torch.zeros(2, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda t, sc, of: project(X, t, sc, of), (theta, s, o))
