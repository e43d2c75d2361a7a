"""The procedural motion generator: shapes, rigid bones, planted feet, conventions, determinism."""

import numpy as np
import pytest

from motionprior.errors import MotionPriorError
from motionprior.skeleton import BONES, JOINT_INDEX as J
from motionprior.synth import (
    HEIGHT_RANGE, MOTION_KINDS, Pose, forward_kinematics, generate_dataset, generate_motion,
    random_body,
)

FOOT_POINTS = [J["l_ankle"], J["l_toe"], J["r_ankle"], J["r_toe"]]


def make(kind, seed=0, num_frames=150, fps=30.0, **style):
    return generate_motion(kind, num_frames=num_frames, fps=fps, rng=np.random.default_rng(seed),
                           **style)


def forward_dir(heading_deg):
    h = np.radians(heading_deg)
    return np.array([np.sin(h), 0.0, np.cos(h)])


def left_dir(heading_deg):
    h = np.radians(heading_deg)
    return np.array([np.cos(h), 0.0, -np.sin(h)])


# every kind, and both ways of turning
CASES = [(k, {}) for k in MOTION_KINDS] + [("turn", {"mode": "in_place"}), ("turn", {"mode": "curve"})]


def test_the_documented_kinds_exist():
    assert {"walk", "run", "turn", "idle", "jump", "wave_one_arm", "wave_both_arms",
            "reach_toward_camera"} <= set(MOTION_KINDS)


@pytest.mark.parametrize("kind,style", CASES)
def test_every_kind_gives_finite_float32_motion_with_metadata(kind, style):
    m = make(kind, seed=1, num_frames=90, **style)
    assert m.joints.shape == (90, 20, 3) and m.joints.dtype == np.float32
    assert np.isfinite(m.joints).all()
    assert m.source == f"synthetic:{kind}" and m.fps == 30.0
    assert m.name.startswith(kind + "_") and m.subject
    contacts = m.meta["contacts"]
    assert contacts.shape == (90, 2) and contacts.dtype == bool
    assert m.meta["kind"] == kind and m.meta["params"]
    # a person, not a point: the head is well above the feet and the body spans a metre or more
    assert (m.joints[:, J["head"], 1] - m.joints[:, FOOT_POINTS, 1].min(axis=1) > 1.0).all()


@pytest.mark.parametrize("kind,style", CASES)
def test_bone_lengths_are_constant_over_time(kind, style):
    m = make(kind, seed=2, **style)
    lengths = m.bone_lengths()
    assert lengths.shape[1] == len(BONES)
    assert lengths.std(axis=0).max() < 1e-5
    assert lengths.min() > 0.03  # no collapsed segment


def test_body_heights_are_in_range_and_match_the_skeleton():
    rng = np.random.default_rng(0)
    heights = []
    for _ in range(200):
        body = random_body(rng)
        heights.append(body.height)
        pose = Pose.zeros(1)
        pose.root_pos[:, 1] = body.pelvis_height
        j = forward_kinematics(body, pose)[0]
        # standing straight with zero angles: feet flat on the floor, head top at the height
        assert abs(j[J["head"], 1] + body.head_top - body.height) < 1e-9
        assert abs(j[J["l_toe"], 1]) < 1e-9 and abs(j[J["r_ankle"], 1] - body.ankle_height) < 1e-9
        assert j[J["l_hip"], 0] > 0 > j[J["r_hip"], 0]  # facing +Z, the left is +X
    assert HEIGHT_RANGE == (1.5, 1.95)
    assert min(heights) >= 1.5 and max(heights) <= 1.95
    assert np.std(heights) > 0.05  # bodies really vary


@pytest.mark.parametrize("kind,style", CASES)
def test_planted_feet_do_not_slide_and_no_foot_goes_below_the_floor(kind, style):
    for seed in (0, 1):
        m = make(kind, seed=seed, **style)
        j = m.joints.astype(np.float64)
        contacts = m.meta["contacts"]
        assert j[:, FOOT_POINTS, 1].min() >= -1e-3
        for k, side in enumerate("lr"):
            both = contacts[1:, k] & contacts[:-1, k]
            for point in ("ankle", "toe"):
                x = j[:, J[f"{side}_{point}"]][:, [0, 2]]
                speed = np.linalg.norm(np.diff(x, axis=0), axis=1) * m.fps
                assert (speed[both] < 0.05).all(), (kind, side, point, speed[both].max())
            # a planted foot rests on the floor: its toe touches y = 0
            if contacts[:, k].any():
                assert np.abs(j[contacts[:, k], J[f"{side}_toe"], 1]).max() < 5e-3


@pytest.mark.parametrize("kind", ["walk", "run"])
def test_gaits_plant_each_foot_regularly(kind):
    m = make(kind, seed=3)
    contacts = m.meta["contacts"]
    frac = contacts.mean(axis=0)
    # walking: each foot flat for roughly a quarter to a third of the stride; running: less
    low, high = (0.15, 0.5) if kind == "walk" else (0.05, 0.35)
    assert ((frac > low) & (frac < high)).all(), frac
    starts = np.diff(contacts.astype(int), axis=0) == 1
    assert (starts.sum(axis=0) >= 3).all()  # several steps per foot in 5 s


def test_walking_goes_forward_at_the_sampled_speed():
    for seed, heading in ((0, 0.0), (1, 90.0), (2, 215.0), (3, 330.0)):
        m = make("walk", seed=seed, heading_deg=heading, curvature_deg=0.0)
        speed = m.meta["params"]["speed"]
        assert 0.7 < speed < 2.0
        pelvis = m.joints[:, J["pelvis"]].astype(np.float64)
        travel = pelvis[-1] - pelvis[0]
        travel[1] = 0.0
        mean_speed = np.linalg.norm(travel) / ((m.num_frames - 1) / m.fps)
        assert abs(mean_speed - speed) < 0.1 * speed
        cos = travel @ forward_dir(heading) / np.linalg.norm(travel)
        assert cos > np.cos(np.radians(10))


def test_running_is_faster_than_walking_and_has_flight():
    walk = [make("walk", seed=s).meta["params"]["speed"] for s in range(5)]
    run = [make("run", seed=s).meta["params"]["speed"] for s in range(5)]
    assert max(walk) < min(run)
    m = make("run", seed=4)
    airborne = m.joints[:, FOOT_POINTS, 1].min(axis=1) > 0.01
    assert airborne.mean() > 0.05  # both feet off the floor now and then


@pytest.mark.parametrize("heading", [0.0, 60.0, 180.0, 290.0])
def test_left_joints_are_on_the_left_of_the_direction_of_travel(heading):
    m = make("walk", seed=5, heading_deg=heading)
    j = m.joints.astype(np.float64)
    travel = np.gradient(j[:, J["pelvis"]], axis=0)
    travel[:, 1] = 0.0
    travel /= np.linalg.norm(travel, axis=1, keepdims=True)
    to_left = np.cross(np.array([0.0, 1.0, 0.0]), travel)  # up x forward = left
    for a, b in (("l_hip", "r_hip"), ("l_shoulder", "r_shoulder"), ("l_knee", "r_knee")):
        across = j[:, J[a]] - j[:, J[b]]
        assert (np.sum(across * to_left, axis=1) > 0).all(), (a, heading)


def test_standing_faces_its_heading_with_left_on_the_left():
    m = make("idle", seed=0, heading_deg=90.0)  # facing +X, so the left is -Z
    j = m.joints.astype(np.float64)
    across = j[:, J["l_hip"]] - j[:, J["r_hip"]]
    assert (across @ left_dir(90.0) > 0.1).all()
    toes = (j[:, J["l_toe"]] - j[:, J["l_ankle"]]) @ forward_dir(90.0)
    assert (toes > 0.1).all()  # the feet point forward


def test_motions_are_smooth():
    for seed in range(3):
        m = make("walk", seed=seed)
        j = m.joints.astype(np.float64)
        accel = np.linalg.norm(np.diff(j, 2, axis=0), axis=-1) * m.fps**2
        # Walking joints average a few m/s^2; 1 cm of frame-to-frame jitter alone would add about
        # 0.01 * sqrt(6) * 30^2 * 1.6 = 35 m/s^2, so 10 m/s^2 rules out jitter and jumps.
        assert accel.mean() < 10.0, accel.mean()
        assert np.percentile(accel, 99) < 60.0
        # ... while the body really moves: the hands swing and the pelvis travels
        assert np.ptp(j[:, J["l_hand"], 1]) > 0.01
        assert np.linalg.norm(j[-1, J["pelvis"]] - j[0, J["pelvis"]]) > 3.0


def test_jump_has_a_ballistic_flight():
    m = make("jump", seed=1, jump_mode="in_place", flight_time=0.45)
    j = m.joints.astype(np.float64)
    airborne = j[:, FOOT_POINTS, 1].min(axis=1) > 0.02
    assert airborne.sum() >= 8
    # well inside a flight the pelvis falls freely: its acceleration is -g
    inner = airborne & np.roll(airborne, 2) & np.roll(airborne, -2)
    accel = np.diff(j[:, J["pelvis"], 1], 2) * m.fps**2
    assert abs(np.median(accel[inner[1:-1]]) + 9.81) < 1.0


def test_wave_one_arm_raises_only_that_arm():
    for side, other in (("left", "r"), ("right", "l")):
        m = make("wave_one_arm", seed=2, side=side, gesture_start=0.0, hold_time=3.0)
        j = m.joints
        s = side[0]
        assert (j[:, J[f"{s}_hand"], 1] > j[:, J["head"], 1]).any()
        assert (j[:, J[f"{other}_hand"], 1] < j[:, J[f"{other}_shoulder"], 1]).all()


def test_wave_both_arms_raises_both():
    m = make("wave_both_arms", seed=3, gesture_start=0.0, hold_time=3.0)
    j = m.joints
    up = (j[:, J["l_hand"], 1] > j[:, J["head"], 1]) & (j[:, J["r_hand"], 1] > j[:, J["head"], 1])
    assert up.mean() > 0.3


def test_reach_brings_both_hands_forward_and_together():
    m = make("reach_toward_camera", seed=4, heading_deg=30.0, reach_start=0.0)
    j = m.joints.astype(np.float64)
    fwd = forward_dir(30.0)
    ahead = [(j[:, J[h]] - j[:, J["chest"]]) @ fwd for h in ("l_hand", "r_hand")]
    gap = np.linalg.norm(j[:, J["l_hand"]] - j[:, J["r_hand"]], axis=1)
    reached = (ahead[0] > 0.4) & (ahead[1] > 0.4) & (gap < 0.25)
    assert reached.any()
    assert (ahead[0] < 0.25).any()  # and the arms come back down


def test_turning_on_the_spot_turns_by_the_sampled_angle():
    m = make("turn", seed=0, mode="in_place", turn_dir="left", turn_deg=180.0, turn_start=0.0,
             step_interval=0.45, heading_deg=0.0, num_frames=300)
    j = m.joints.astype(np.float64)
    across = j[:, J["l_hip"]] - j[:, J["r_hip"]]
    yaw = np.unwrap(np.arctan2(-across[:, 2], across[:, 0]))  # left = (cos h, 0, -sin h)
    assert abs(np.degrees(yaw[-1] - yaw[0]) - 180.0) < 15.0
    pelvis = j[:, J["pelvis"]][:, [0, 2]]
    assert np.linalg.norm(pelvis - pelvis[0], axis=1).max() < 0.3
    assert (~m.meta["contacts"]).any()  # it steps


def test_same_seed_same_data_and_different_seeds_differ():
    a = generate_dataset(2, 3, num_frames=40, seed=7)
    b = generate_dataset(2, 3, num_frames=40, seed=7)
    c = generate_dataset(2, 3, num_frames=40, seed=8)
    assert [m.name for m in a] == [m.name for m in b]
    assert all(np.array_equal(x.joints, y.joints) for x, y in zip(a, b))
    assert all(not np.allclose(x.joints, y.joints) for x, y in zip(a, c))
    m1, m2 = make("walk", seed=11), make("walk", seed=11)
    assert np.array_equal(m1.joints, m2.joints)
    speeds = {round(make("walk", seed=s).meta["params"]["speed"], 3) for s in range(6)}
    assert len(speeds) == 6


def test_the_global_random_state_is_untouched():
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    generate_dataset(2, 2, num_frames=20, seed=0)
    assert np.array_equal(np.random.get_state()[1], before)


def test_dataset_mixes_kinds_per_subject_with_one_body_each():
    ms = generate_dataset(4, 5, num_frames=30, seed=0)
    assert len(ms) == 20 and len({m.name for m in ms}) == 20
    subjects = sorted({m.subject for m in ms})
    assert subjects == ["synth_s00", "synth_s01", "synth_s02", "synth_s03"]
    for s in subjects:
        mine = [m for m in ms if m.subject == s]
        assert len({m.meta["kind"] for m in mine}) == 5
        assert len({m.meta["body"]["height"] for m in mine}) == 1
    assert len({m.meta["body"]["height"] for m in ms}) == 4
    counts = [sum(m.meta["kind"] == k for m in ms) for k in MOTION_KINDS]
    assert max(counts) - min(counts) <= 1
    only = generate_dataset(2, 2, num_frames=20, kinds=["jump"], seed=0)
    assert {m.meta["kind"] for m in only} == {"jump"}


def test_default_dataset_has_its_documented_size():  # its speed: benchmarks/synth.py
    ms = generate_dataset()
    assert len(ms) == 48 and {m.num_frames for m in ms} == {150}


def test_unknown_kind_is_a_clear_error():
    with pytest.raises(MotionPriorError, match="unknown motion kind 'moonwalk'") as info:
        make("moonwalk")
    for kind in MOTION_KINDS:
        assert kind in str(info.value)
    with pytest.raises(MotionPriorError, match="unknown motion kind"):
        generate_dataset(1, 1, kinds=["walk", "fly"])


def test_bad_arguments_are_clear_errors():
    with pytest.raises(MotionPriorError, match="unknown style parameter"):
        make("walk", sped=1.0)
    with pytest.raises(MotionPriorError, match="side"):
        make("wave_one_arm", side="middle")
    with pytest.raises(MotionPriorError, match="num_frames"):
        make("walk", num_frames=0)
    with pytest.raises(MotionPriorError, match="fps"):
        make("walk", fps=-1.0)
    with pytest.raises(MotionPriorError, match="rng"):
        generate_motion("walk", rng=42)


def test_style_keywords_fix_parameters():
    m = make("walk", seed=0, speed=1.4, heading_deg=45.0)
    assert m.meta["params"]["speed"] == 1.4 and m.meta["params"]["heading_deg"] == 45.0
    body = random_body(np.random.default_rng(9), subject="alice")
    m = generate_motion("run", rng=np.random.default_rng(0), body=body, num_frames=20)
    assert m.subject == "alice" and m.meta["body"]["height"] == body.height
