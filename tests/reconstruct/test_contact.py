"""Foot-contact detection and line-of-sight slip removal (motionprior.reconstruct.contact).

Scenes: a procedural motion put into the camera frame with a yaw and a known pitch, then given
a smooth random rigid drift along the camera z axis (a smoothed random walk spanning 20 cm) and
small i.i.d. noise, as an orthographic reconstruction would have it.
"""

import math

import numpy as np
import pytest
import torch

from motionprior import metrics
from motionprior.camera import to_camera, world_to_camera
from motionprior.errors import MotionPriorError
from motionprior.reconstruct.contact import (
    ContactResult, _fill_and_prune, _ground_basis, _hysteresis, camera_up, detect_contacts,
    foot_features, remove_slip, skating, smooth_offsets,
)
from motionprior.synth import generate_motion

FPS = 30.0
YAW, PITCH = 0.6, 0.3  # radians; the camera looks down by about 17 degrees

pytestmark = pytest.mark.usefixtures("one_thread")


def _drift(T, seed, span=0.2):
    """(T,) smooth random walk along the line of sight, zero mean, peak-to-peak ``span`` metres."""
    g = torch.Generator().manual_seed(seed)
    w = torch.cumsum(torch.randn(T, generator=g, dtype=torch.float64), 0)
    k = torch.exp(-0.5 * (torch.arange(-30, 31, dtype=torch.float64) / 10.0) ** 2)
    k = k / k.sum()
    w = torch.nn.functional.conv1d(torch.nn.functional.pad(w[None, None], (30, 30), mode="replicate"),
                                   k.view(1, 1, -1))[0, 0]
    w = w - w.mean()
    return w * (span / (w.max() - w.min()))


def _scene(kind="walk", *, yaw=YAW, pitch=PITCH, drift=0.2, noise=0.001, seed=0, T=120):
    """(true camera-frame joints, observed joints, drift, up, true contacts), float64 metres."""
    m = generate_motion(kind, rng=np.random.default_rng(seed), num_frames=T)
    true = to_camera(torch.as_tensor(m.joints, dtype=torch.float64), torch.tensor(yaw, dtype=torch.float64), pitch)
    true[..., 2] += 5.0  # 5 m in front of the camera
    d = _drift(T, seed + 1, drift) if drift else torch.zeros(T, dtype=torch.float64)
    obs = true.clone()
    obs[..., 2] += d[:, None]
    if noise:
        obs += noise * torch.randn(obs.shape, generator=torch.Generator().manual_seed(seed + 2), dtype=torch.float64)
    return true, obs, d, camera_up(yaw, pitch), torch.as_tensor(m.meta["contacts"])


def _rigid_depth_error(joints, true):
    """(T,) mean camera-z error per frame, less its mean (the unobservable constant)."""
    e = (joints.double() - true)[..., 2].mean(1)
    return e - e.mean()


# --------------------------------------------------------------------------------------------
# up vector and skating helper


def test_camera_up_is_world_vertical_in_camera_coordinates():
    for theta, pitch, roll in [(0.0, 0.0, 0.0), (0.7, 0.3, 0.0), (-2.0, 0.5, 0.1)]:
        R = world_to_camera(torch.tensor(theta, dtype=torch.float64), pitch, roll)
        expected = R @ torch.tensor([0.0, 1.0, 0.0], dtype=torch.float64)
        assert torch.allclose(camera_up(theta, pitch, roll), expected, atol=1e-12)
    assert torch.allclose(camera_up(), torch.tensor([0.0, -1.0, 0.0], dtype=torch.float64))
    # a pitched camera sees the vertical partly along its optical axis
    assert abs(float(camera_up(0.0, PITCH)[2])) == pytest.approx(math.sin(PITCH))


def test_skating_equals_metrics_foot_skating_in_the_world_frame():
    m = generate_motion("walk", rng=np.random.default_rng(3), num_frames=60)
    world = torch.as_tensor(m.joints, dtype=torch.float64)
    world = world + 0.01 * torch.randn(world.shape, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    contacts = torch.as_tensor(m.meta["contacts"])
    cam = to_camera(world, torch.tensor(1.1, dtype=torch.float64), PITCH)
    expected = float(metrics.foot_skating(world, contacts, FPS, up=1))
    assert expected > 0.05  # the noise makes the feet skate
    assert skating(cam, contacts, FPS, camera_up(1.1, PITCH)) == pytest.approx(expected, rel=1e-9)
    # and using the level-camera vertical for a pitched camera measures something else
    assert skating(cam, contacts, FPS) != pytest.approx(expected, rel=1e-3)


def test_planted_feet_sit_on_the_floor_along_a_pitched_up():
    true, _, _, up, contacts = _scene(noise=0.0, drift=0.0)
    _, height = foot_features(true, FPS, up)
    assert height[contacts].abs().max() < 0.005
    assert height[~contacts].max() > 0.05  # swinging feet are well above it
    # with the level vertical the "heights" of a pitched view mix in depth and are wrong
    _, wrong = foot_features(true, FPS, (0.0, -1.0, 0.0), floor_window_s=None)
    assert wrong[contacts].abs().max() > 0.05


# --------------------------------------------------------------------------------------------
# detection


def test_detect_contacts_agrees_with_true_contacts_on_a_drifting_pitched_walk():
    _, obs, _, up, true_contacts = _scene("walk")
    contacts = detect_contacts(obs, FPS, up)
    assert contacts.shape == (120, 2) and contacts.dtype == torch.bool
    agreement = float((contacts == true_contacts).double().mean())
    # measured: 0.946 (precision 0.84, recall 1.00); the misses are heel-strike / heel-rise
    # frames, which the generator does not count as contact
    print(f"walk contact agreement {agreement:.3f}")
    assert agreement >= 0.85
    # always-in-contact or never-in-contact would not pass
    trivial = max(float(true_contacts.double().mean()), float(1 - true_contacts.double().mean()))
    assert trivial < 0.85
    tp = float((contacts & true_contacts).sum())
    assert tp / float(contacts.sum()) > 0.75 and tp / float(true_contacts.sum()) > 0.9
    # every true stance is found on both feet
    for side in range(2):
        assert contacts[:, side].any() and (~contacts[:, side]).any()


def test_detect_contacts_walking_along_the_line_of_sight():
    """A walk straight away from the camera: a swinging foot moves mostly in depth, which the
    image does not see; the 3D refining pass must still reject it."""
    m = generate_motion("walk", rng=np.random.default_rng(0), num_frames=120)
    yaw = -math.radians(m.meta["params"]["heading_deg"])  # walking direction -> camera z
    _, obs, _, up, true_contacts = _scene("walk", yaw=yaw)
    agreement = float((detect_contacts(obs, FPS, up) == true_contacts).double().mean())
    print(f"walk along the line of sight: agreement {agreement:.3f}")
    assert agreement >= 0.85


def test_detect_contacts_on_a_jump():
    _, obs, _, up, true_contacts = _scene("jump")
    contacts = detect_contacts(obs, FPS, up)
    agreement = float((contacts == true_contacts).double().mean())
    print(f"jump contact agreement {agreement:.3f}")  # measured 0.992
    assert agreement >= 0.9
    assert (~contacts.any(1)).sum() >= 0.8 * (~true_contacts.any(1)).sum()  # the flight is found


def test_cleanup_hysteresis_gaps_and_minimum_duration():
    strong = torch.tensor([0, 0, 1, 0, 0, 0, 0, 0, 0, 0], dtype=torch.bool)
    weak = torch.tensor([0, 1, 1, 1, 1, 0, 0, 1, 1, 0], dtype=torch.bool)
    # the weak run that holds a strong frame is kept; the weak-only run is not
    assert _hysteresis(strong, weak).tolist() == [0, 1, 1, 1, 1, 0, 0, 0, 0, 0]
    mask = torch.tensor([1, 1, 0, 1, 1, 0, 0, 0, 1, 0, 0, 1, 1, 1], dtype=torch.bool)
    # the 1-frame gap is closed, the 3- and 2-frame gaps are kept; then the lone frame (a run
    # of 1) is dropped
    out = _fill_and_prune(mask, min_gap=2, min_run=2)
    assert out.tolist() == [1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 1, 1, 1]
    # gaps at the very start or end are not "inside" a contact
    edge = torch.tensor([0, 1, 1, 1, 0], dtype=torch.bool)
    assert _fill_and_prune(edge, min_gap=5, min_run=1).tolist() == [0, 1, 1, 1, 0]


def test_detect_contacts_min_duration_drops_short_contacts():
    _, obs, _, up, _ = _scene("walk", noise=0.0)
    base = detect_contacts(obs, FPS, up)
    none = detect_contacts(obs, FPS, up, min_duration=10.0)  # longer than the whole take
    assert base.any() and not none.any()


# --------------------------------------------------------------------------------------------
# slip removal


def test_remove_slip_halves_foot_skating_and_removes_the_drift():
    true, obs, drift, up, true_contacts = _scene("walk", noise=0.0005)
    result = remove_slip(obs, detect_contacts(obs, FPS, up), FPS, up)
    assert isinstance(result, ContactResult)
    before = skating(obs, true_contacts, FPS, up)
    after = skating(result.joints, true_contacts, FPS, up)
    # measured: 0.085 -> 0.021 m/s (the floor left is the noise); drift 5.9 cm -> 0.5 cm rms
    print(f"walk skating {before:.3f} -> {after:.3f} m/s")
    assert after <= 0.5 * before
    residual = _rigid_depth_error(result.joints, true)
    print(f"walk rigid depth error {drift.std():.4f} -> {residual.std():.4f} m")
    assert residual.std() < 0.2 * drift.std()
    # the result's own numbers are the same measure on its contacts
    assert result.skating_before == pytest.approx(skating(obs, result.contacts, FPS, up))
    assert result.skating_after == pytest.approx(skating(result.joints, result.contacts, FPS, up))
    assert result.skating_after < 0.5 * result.skating_before


def test_remove_slip_on_a_run():
    """Running contacts last about 3 frames and leave long flights to interpolate across."""
    true, obs, drift, up, true_contacts = _scene("run")
    contacts = detect_contacts(obs, FPS, up)
    tp = float((contacts & true_contacts).sum())
    assert tp / float(contacts.sum()) > 0.9 and tp / float(true_contacts.sum()) > 0.8
    result = remove_slip(obs, contacts, FPS, up)
    residual = _rigid_depth_error(result.joints, true)
    # measured: agreement 0.988, rigid depth error 0.059 -> 0.016 m, skating 0.090 -> 0.041 m/s
    print(f"run: agreement {float((contacts == true_contacts).double().mean()):.3f}, "
          f"rigid depth error {drift.std():.4f} -> {residual.std():.4f} m")
    assert residual.std() < 0.5 * drift.std()
    assert skating(result.joints, true_contacts, FPS, up) < 0.6 * skating(obs, true_contacts, FPS, up)


def test_step_one_leaves_the_orthographic_projection_unchanged():
    _, obs, _, up, true_contacts = _scene("walk")
    obs32 = obs.float()
    result = remove_slip(obs32, true_contacts, FPS, up)
    assert result.joints.dtype == torch.float32 and result.joints.shape == obs32.shape
    assert torch.equal(result.joints[..., :2], obs32[..., :2])  # bit for bit
    assert result.depth_offset.shape == (120,)
    assert result.depth_offset.abs().max() > 0.05  # it did move the body in depth
    assert torch.allclose(result.joints[..., 2] - obs32[..., 2], result.depth_offset[:, None], atol=1e-5)
    assert abs(float(result.depth_offset.double().mean())) < 1e-6  # the mean depth is kept
    assert not result.slide_offset.any()
    assert torch.equal(result.contacts, true_contacts)


def test_motion_without_drift_is_left_nearly_unchanged():
    # exact data and exact contacts: nothing to correct, nothing corrected
    true, obs, _, up, true_contacts = _scene("walk", drift=0.0, noise=0.0)
    exact = remove_slip(obs, true_contacts, FPS, up)
    assert exact.depth_offset.abs().max() < 1e-9
    assert torch.allclose(exact.joints, obs, atol=1e-9)
    # with noise and detected contacts only a small correction is made
    true, obs, _, up, true_contacts = _scene("walk", drift=0.0, noise=0.0005)
    result = remove_slip(obs, detect_contacts(obs, FPS, up), FPS, up)
    print(f"no drift: max |depth offset| {result.depth_offset.abs().max():.4f} m")  # measured 0.003
    assert result.depth_offset.abs().max() < 0.01
    assert _rigid_depth_error(result.joints, true).std() < 0.005
    assert skating(result.joints, true_contacts, FPS, up) <= 1.05 * skating(obs, true_contacts, FPS, up)
    # control: the same walk with drift is corrected by far more
    _, drifting, _, _, _ = _scene("walk", noise=0.0005)
    moved = remove_slip(drifting, detect_contacts(drifting, FPS, up), FPS, up)
    assert moved.depth_offset.abs().max() > 0.05


def test_standing_motion_loses_its_drift():
    true, obs, drift, up, true_contacts = _scene("idle")
    assert true_contacts.all()
    contacts = detect_contacts(obs, FPS, up)
    assert contacts.double().mean() >= 0.95
    result = remove_slip(obs, contacts, FPS, up)
    residual = _rigid_depth_error(result.joints, true)
    print(f"idle rigid depth error {drift.std():.4f} -> {residual.std():.4f} m")  # 0.059 -> 0.0014
    assert drift.std() > 0.05
    assert residual.std() < 0.005
    assert torch.allclose(result.depth_offset.double(), -drift, atol=0.02)


def test_robust_weights_resist_wrong_contacts():
    """A foot marked as planted while it swings must not drag the correction along."""
    true, obs, drift, up, true_contacts = _scene("walk", noise=0.0005)
    left = true_contacts[:, 0]
    cases = {
        # the right foot also "planted" whenever the left one is
        "overlap": torch.stack([left, true_contacts[:, 1] | left], 1),
        # the right foot "planted" all along (where it is the only data nothing can tell)
        "always": torch.stack([left, torch.ones_like(left)], 1),
    }
    errors = {}
    for name, contacts in cases.items():
        robust = remove_slip(obs, contacts, FPS, up)
        plain = remove_slip(obs, contacts, FPS, up, outlier_speed=None)
        errors[name] = (float(_rigid_depth_error(plain.joints, true).std()),
                        float(_rigid_depth_error(robust.joints, true).std()))
    # measured: overlap 0.391 -> 0.020 m, always 0.430 -> 0.055 m (drift 0.059 m)
    print("wrong contacts, rigid depth error plain -> robust:", errors)
    assert errors["overlap"][1] < 0.1 * errors["overlap"][0]
    assert errors["overlap"][1] < 0.5 * float(drift.std())
    assert errors["always"][1] < 0.2 * errors["always"][0]


def test_fix_sliding_removes_ground_plane_slide_only_when_asked():
    true, obs, _, up, true_contacts = _scene("idle", noise=0.0005)
    g1 = _ground_basis(up)[0]
    slide = 0.1 * torch.sin(torch.linspace(0.0, 3.0, obs.shape[0], dtype=torch.float64))
    sliding = obs + slide[:, None, None] * g1  # reconstruction noise that slides the body sideways
    step1 = remove_slip(sliding, true_contacts, FPS, up)
    both = remove_slip(sliding, true_contacts, FPS, up, fix_sliding=True)
    assert not step1.slide_offset.any()
    assert both.skating_after < 0.5 * step1.skating_after
    # the extra translation lies in the ground plane and stays small
    assert (both.slide_offset.double() @ up).abs().max() < 1e-6
    assert 0.01 < float(both.slide_offset.norm(dim=-1).max()) < 0.1
    # ... and it does move the body in the image: that is the documented trade-off
    assert not torch.equal(both.joints[..., :2], sliding[..., :2])
    assert torch.equal(both.depth_offset, step1.depth_offset)


def test_smooth_offsets_solves_its_least_squares_problem():
    """The banded closed form equals a dense solve of the same normal equations."""
    g = torch.Generator().manual_seed(5)
    T, K, fps, smooth, tension, ridge = 40, 2, 25.0, 0.15, 0.02, 0.3
    v = torch.randn(T - 1, K, generator=g, dtype=torch.float64)
    w = (torch.rand(T - 1, generator=g, dtype=torch.float64) > 0.4).double() * 2.0
    got = smooth_offsets(v, w, fps, smooth, tension=tension, ridge=ridge)
    D1 = torch.diff(torch.eye(T, dtype=torch.float64), dim=0)        # (T - 1, T)
    D2 = torch.diff(torch.eye(T, dtype=torch.float64), n=2, dim=0)   # (T - 2, T)
    W = torch.diag(w * fps)
    A = D1.T @ W @ D1 + smooth ** 2 * fps ** 3 * D2.T @ D2 + tension * fps * D1.T @ D1 \
        + ridge / fps * torch.eye(T, dtype=torch.float64)
    b = -D1.T @ W @ (v / fps)
    assert torch.allclose(got, torch.linalg.solve(A, b), atol=1e-10)
    # without a ridge the free constant is fixed by a zero mean; a constant velocity is undone
    ramp = smooth_offsets(torch.full((T - 1, 1), 0.5, dtype=torch.float64), torch.ones(T - 1), fps, 0.1)
    assert abs(float(ramp.mean())) < 1e-12
    assert torch.allclose(torch.diff(ramp[:, 0]) * fps, torch.full((T - 1,), -0.5, dtype=torch.float64), atol=1e-6)


# --------------------------------------------------------------------------------------------
# bad input


@pytest.mark.parametrize("joints, match", [
    (torch.zeros(10, 19, 3), r"\(T, 20, 3\)"),
    (torch.zeros(10, 20, 2), r"\(T, 20, 3\)"),
    (torch.zeros(20, 3), r"\(T, 20, 3\)"),
    (torch.zeros(1, 20, 3), "at least 2 frames"),
    (torch.full((10, 20, 3), float("nan")), "NaN"),
    ("walk", r"\(T, 20, 3\)"),
])
def test_bad_joints_raise(joints, match):
    with pytest.raises(MotionPriorError, match=match):
        detect_contacts(joints, FPS)
    with pytest.raises(MotionPriorError, match=match):
        remove_slip(joints, torch.zeros(10, 2, dtype=torch.bool), FPS)


@pytest.mark.parametrize("fps", [0, -30.0, float("nan"), float("inf"), "30", None, True])
def test_bad_fps_raises(fps):
    joints = torch.zeros(10, 20, 3)
    with pytest.raises(MotionPriorError, match="fps must be a positive number"):
        detect_contacts(joints, fps)
    with pytest.raises(MotionPriorError, match="fps must be a positive number"):
        remove_slip(joints, torch.zeros(10, 2, dtype=torch.bool), fps)


def test_bad_contacts_up_and_options_raise():
    joints = torch.zeros(10, 20, 3)
    ok = torch.zeros(10, 2, dtype=torch.bool)
    # control: the same call with good arguments works
    assert remove_slip(joints, ok, FPS, (0.0, 2.0, 0.0)).joints.shape == (10, 20, 3)
    assert detect_contacts(joints, FPS, torch.tensor([0.0, -1.0, 0.0])).shape == (10, 2)
    with pytest.raises(MotionPriorError, match=r"contacts must be \(T, 2\).*T = 10"):
        remove_slip(joints, torch.zeros(9, 2, dtype=torch.bool), FPS)
    with pytest.raises(MotionPriorError, match=r"contacts must be \(T, 2\)"):
        remove_slip(joints, torch.zeros(10, 3, dtype=torch.bool), FPS)
    with pytest.raises(MotionPriorError, match="booleans"):
        remove_slip(joints, torch.full((10, 2), 0.5), FPS)
    for up, match in [((0.0, 0.0, 0.0), "non-zero"), ((0.0, 1.0), "3-vector"), ("up", "3-vector")]:
        with pytest.raises(MotionPriorError, match=match):
            detect_contacts(joints, FPS, up)
        with pytest.raises(MotionPriorError, match=match):
            remove_slip(joints, ok, FPS, up)
    with pytest.raises(MotionPriorError, match="speed_threshold"):
        detect_contacts(joints, FPS, speed_threshold=0.0)
    with pytest.raises(MotionPriorError, match="hysteresis"):
        detect_contacts(joints, FPS, hysteresis=0.5)
    with pytest.raises(MotionPriorError, match="refine"):
        detect_contacts(joints, FPS, refine=-1)
    with pytest.raises(MotionPriorError, match="floor_percentile"):
        detect_contacts(joints, FPS, floor_percentile=150)
    with pytest.raises(MotionPriorError, match="smooth"):
        remove_slip(joints, ok, FPS, smooth=-1.0)
    with pytest.raises(MotionPriorError, match="cannot both be 0"):
        remove_slip(joints, ok, FPS, smooth=0.0, tension=0.0)
    with pytest.raises(MotionPriorError, match="outlier_speed"):
        remove_slip(joints, ok, FPS, outlier_speed=0.0)


def test_numpy_input_and_no_contacts():
    m = generate_motion("idle", rng=np.random.default_rng(1), num_frames=40)
    joints = to_camera(torch.as_tensor(m.joints), torch.tensor(0.0)).numpy()
    drift = np.linspace(-0.1, 0.1, 40, dtype=np.float32)
    joints[..., 2] += drift[:, None]
    # no contact: nothing to enforce, no correction
    free = remove_slip(joints, np.zeros((40, 2), bool), FPS)
    assert free.joints.dtype == torch.float32
    assert not free.depth_offset.any()
    assert free.skating_before == 0.0 and free.skating_after == 0.0
    # control: both feet planted (as 0 / 1 numbers), the drift goes
    planted = remove_slip(joints, np.ones((40, 2), np.int64), FPS)
    assert np.allclose(planted.depth_offset.numpy(), -drift, atol=2e-3)
