"""Dog Code on small real subsets: FSQ, the rule-based retargeter, training steps, checkpoints, mapping."""

from __future__ import annotations

import time

import numpy as np
import pytest
import torch

from eval.synchrony import limb_synchrony
from hub.errors import MotionValueError
from hub.kinematics import pose_fk
from hub.store import HubStore, content_revision
from model_zoo.dogcode.configuration import DogCodeConfig, preset
from model_zoo.dogcode.data import front_columns, intermediate_windows, load_dog, load_human, mirror_tracks
from model_zoo.dogcode.inference import PAW_TIPS, DogMotion, Mapper, OnlineMapper, dog_motion_to_motion, load_model
from model_zoo.dogcode.method import METHOD
from model_zoo.dogcode.modeling import FSQ, EncoderStream
from model_zoo.dogcode.planting import PawPlanter, RearStepper, _held, _runs, stances
from model_zoo.dogcode.retargeter import OnlineRetargeter, Retargeter, _unwrap_after, human_joints
from model_zoo.dogcode.training import Trainer
from model_zoo.registry import save_checkpoint
from tests.conftest import shared_path

TINY = dict(encoder_hidden=16, decoder_hidden=24, batch_size=8, steps=40, rear_steps=10)


@pytest.fixture(scope="module")
def store(real_store) -> HubStore:
    return real_store


@pytest.fixture(scope="module")
def data(store):
    cfg = preset("budget", **TINY)
    dog = load_dog(store.dataset_dir("motionhub/dog-mocap"), cfg)
    retargeter = Retargeter(dog.skeleton, dog.neutral)
    clips = load_human(store.dataset_dir("motionhub/human-vr-tracks"), cfg)
    test = load_human(store.dataset_dir("motionhub/human-vr-tracks"), cfg, split="test")
    return cfg, dog, retargeter, clips, test


# -- FSQ -------------------------------------------------------------------------------------------
def test_fsq_has_exactly_l_to_the_n_codes_and_passes_gradients():
    fsq = FSQ(3)
    z = (torch.randn(20000, 4) * 3).requires_grad_()
    codes = fsq.codes(z)
    assert len(torch.unique(codes)) == 3**4 and int(codes.min()) == 0 and int(codes.max()) == 80
    q = fsq(z)
    assert set(torch.unique(q).tolist()) == {-1.0, 0.0, 1.0}
    q.sum().backward()
    assert z.grad is not None and (z.grad.abs() > 0).float().mean() > 0.5  # straight-through: tanh's gradient
    q4 = FSQ(4)(z)  # even L: the grid shifted by 1/2
    with torch.no_grad():  # inference takes the rounding alone: the same values
        assert torch.equal(fsq(z), q.detach()) and torch.equal(FSQ(4)(z), q4.detach())


# -- the rule-based retargeter ---------------------------------------------------------------------
def test_retargeter_switches_to_the_arms_on_a_real_sitting_clip_within_the_blend(data):
    cfg, dog, retargeter, _, test = data
    clip = next(c for c in test if c.clip == "cmu_subject14/14_30")
    r = retargeter.retarget(clip.positions, clip.rotations, clip.fps)
    assert 0.4 < r.state.mean() < 0.8  # CMU 14: seated about 63 % of the time (SOURCES.md)
    switches = np.flatnonzero(np.diff(r.state))
    assert 3 <= len(switches) <= 5  # sits down, stands up, sits again, starts to stand: no chattering
    step = 1.0 / (retargeter.config.blend_s * clip.fps)
    assert np.abs(np.diff(r.sitting)).max() <= step + 1e-9  # the blend weight never jumps
    # while the blend runs, the front legs move per frame no more than in ordinary motion (a 6D step of 0.5 is about 30 deg)
    front = r.poses[:, front_columns(retargeter.names)]
    jumps = np.abs(np.diff(front, axis=0)).max(axis=1)
    blending = (r.sitting[1:] > 0) & (r.sitting[1:] < 1) | (np.diff(r.state) != 0)
    assert blending.sum() >= 3 * retargeter.config.blend_s * clip.fps and jumps[blending].max() < 0.5


def test_retargeter_walk_moves_the_paws_in_step_and_mirrors(data):
    cfg, dog, retargeter, clips, test = data
    walk = next(c for c in clips + test if "walk_normal" in c.clip)
    r = retargeter.retarget(walk.positions, walk.rotations, walk.fps)
    assert r.state.max() == 0  # a walk never switches to the arms
    pos = dog_motion_to_motion(
        Mapper(None, dog.skeleton, dog.neutral).map(walk.positions, walk.rotations, walk.fps), dog.skeleton
    ).positions()
    paws = pos[:, [dog.skeleton.index("LeftHand_end"), dog.skeleton.index("RightHand_end")], 2]
    assert (paws.max(axis=0) - paws.min(axis=0) > 0.04).all()  # both paws lift
    assert np.corrcoef(paws[:, 0], paws[:, 1])[0, 1] < 0  # alternately, like the human feet
    ankles = human_joints(walk.positions, walk.rotations)
    for k, side in enumerate(
        ("left", "right")
    ):  # each paw lifts and lands with its human foot, planted at the neutral paw's height
        sync = limb_synchrony(
            ankles[f"{side}_ankle"],
            walk.fps,
            pos[:, dog.skeleton.index(f"{side.capitalize()}Hand_end")],
            walk.fps,
            source_baseline="low",
            target_baseline="low",
            speed=np.inf,
            target_scale=retargeter.scale,
        )
        assert min(sync.precision, sync.recall) >= 0.9 and sync.matched >= 8, sync
        assert np.percentile(paws[:, k], 20) - paws[:, k].min() < 0.005
    m_pos, m_rot = mirror_tracks(walk.positions, walk.rotations)
    mirrored = retargeter.retarget(m_pos, m_rot, walk.fps)
    assert np.abs(mirrored.root_xy[:, 1] + r.root_xy[:, 1]).max() < 1e-6


def test_tracker_poses_of_a_mirrored_body_are_the_mirrored_tracker_poses():
    """``tracker_poses(mirror(body)) == mirror_tracks(tracker_poses(body))`` on a real walk, mirroring twice is the
    identity, and the comparison would see a side left unswapped."""
    from hub.datasets.icub_retargets import canonical_walk, walking_clips
    from hub.human_body import tracker_poses
    from hub.kinematics import forward_kinematics
    from hub.transforms import mirror

    clip = walking_clips(shared_path("human"), ["bandai_namco/dataset-2/dataset-2_walk_normal_001"])[0]
    body = canonical_walk(clip.load(), clip.mapping).slice(0, 150)

    def trackers(motion):
        positions, world = forward_kinematics(motion.skeleton, motion.rotations, motion.root_positions)
        return tracker_poses(motion.skeleton, positions, world)

    positions, rotations = trackers(body)
    got_p, got_r = trackers(mirror(body))
    want_p, want_r = mirror_tracks(positions, rotations)
    assert np.abs(got_p - want_p).max() < 0.003 and np.abs(got_r - want_r).max() < 0.01  # the rest's 1-2 mm asymmetry
    twice_p, twice_r = mirror_tracks(want_p, want_r)
    assert np.array_equal(twice_p, positions) and np.array_equal(twice_r, rotations)
    unswapped = positions @ np.diag([1.0, -1.0, 1.0])  # reflected, left and right devices not swapped
    assert np.abs(got_p - unswapped).max() > 0.2


def test_a_mirrored_walk_maps_to_the_mirrored_dog_frame_by_frame(data):
    """R (and planting) on a walk's mirror image give the mirror image of the walk's dog, joint by joint."""
    from hub.transforms import mirror

    _, dog, _, clips, test = data
    walk = next(c for c in clips + test if "walk_normal" in c.clip)
    mapper = Mapper(None, dog.skeleton, dog.neutral)
    original = dog_motion_to_motion(mapper.map(walk.positions, walk.rotations, walk.fps), dog.skeleton)
    m_pos, m_rot = mirror_tracks(walk.positions, walk.rotations)
    mirrored = dog_motion_to_motion(mapper.map(m_pos, m_rot, walk.fps), dog.skeleton)
    error = np.linalg.norm(mirrored.positions() - mirror(original).positions(), axis=-1)
    paws = [dog.skeleton.index(n) for n in PAW_TIPS]
    assert error.max() < 0.01, f"largest joint difference {error.max():.4f} m, paws {error[:, paws].max(0)}"
    swapped = np.linalg.norm(mirrored.positions() - original.positions() * [1.0, -1.0, 1.0], axis=-1)
    assert swapped[:, paws].max() > 0.05  # a left/right swap left out would show


def test_retargeter_needs_all_six_trackers(data):
    _, _, retargeter, clips, _ = data
    positions = clips[0].positions.copy()
    positions[5, 3] = np.nan
    with pytest.raises(MotionValueError, match="pelvis is missing.*frame 5"):
        retargeter.retarget(positions, clips[0].rotations, 20.0)


# -- training --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def trained(data):
    cfg, dog, retargeter, clips, _ = data
    trainer = Trainer(cfg, dog, intermediate_windows(clips, retargeter, cfg), retargeter)
    return trainer


def test_a_few_training_steps_on_real_data_reduce_every_loss(trained):
    torch.manual_seed(1)
    mi, mq = trained.i[:16], trained.q[:16]
    with torch.no_grad():
        before = {k: float(v) for k, v in trained.autoencoder_losses(mi, mq).items()}
    for _step in range(0, 60, 2):  # generator steps only, on the fixed batch
        losses = trained.autoencoder_losses(mi, mq)
        trained.opt_ae.zero_grad()
        losses["total"].backward()
        trained.opt_ae.step()
    with torch.no_grad():
        after = {k: float(v) for k, v in trained.autoencoder_losses(mi, mq).items()}
    for key in ("rec", "fk", "ee", "ground", "total"):  # ground: the front paws' heights above the lowest paw, R's
        assert after[key] < before[key], (key, before[key], after[key])
    assert np.isfinite(list(after.values())).all()
    # the adversarial term (weight 0.1) can rise while the total falls: its own gradient must lower it
    for _step in range(10):
        adv = trained.autoencoder_losses(mi, mq)["adv"]
        trained.opt_ae.zero_grad()
        adv.backward()
        trained.opt_ae.step()
    with torch.no_grad():
        assert float(trained.autoencoder_losses(mi, mq)["adv"]) < after["adv"]
    rear = trained.rear[:16]
    with torch.no_grad():
        rear_before = trained.rear_losses(mi, mq, rear)
    for _step in range(10):  # D^Qrear's generator steps, on the same fixed batch
        losses = trained.rear_losses(mi, mq, rear)
        trained.opt_rear.zero_grad()
        losses["total"].backward()
        trained.opt_rear.step()
    with torch.no_grad():
        rear_after = trained.rear_losses(mi, mq, rear)
    for key in ("rear_rec", "rear_ground"):  # rear_ground: the same heights on D^Qrear's own rear body
        assert float(rear_after[key]) < float(rear_before[key]), key


def test_paw_heights_are_the_numpy_fk_of_the_assembled_pose_above_the_lowest_paw(data):
    """The ground term's heights: torch FK of front + rear on the neutral pose equals hub.kinematics' on real poses."""
    from hub.dog import PAW_TIPS
    from hub.kinematics import pose_fk
    from model_zoo.dogcode.data import rear_columns
    from model_zoo.dogcode.training import PawHeights

    cfg, dog, retargeter, clips, _ = data
    heights = PawHeights(dog.skeleton, dog.names, dog.neutral)
    front, rear = dog.front[:3, ::7], dog.rear[:3, ::7]  # real dog frames (3, 9, 48) and (3, 9, 69)
    got = heights(torch.as_tensor(front, dtype=torch.float32), torch.as_tensor(rear, dtype=torch.float32)).numpy()
    pose = np.tile(dog.neutral, (*front.shape[:2], 1))
    pose[..., front_columns(dog.names)], pose[..., rear_columns(dog.names)] = front, rear

    def above_lowest(poses: np.ndarray) -> np.ndarray:
        z = pose_fk(dog.skeleton, poses.reshape(-1, poses.shape[-1]))[0][
            :, [dog.skeleton.index(n) for n in PAW_TIPS], 2
        ]
        return (z - z.min(-1, keepdims=True)).reshape(got.shape)

    assert np.abs(got - above_lowest(pose)).max() < 1e-5 and got.min() == 0.0
    on_neutral = heights(torch.as_tensor(front, dtype=torch.float32)).numpy()  # rear None: the neutral rear body
    pose[..., rear_columns(dog.names)] = dog.neutral[rear_columns(dog.names)]
    assert np.abs(on_neutral - above_lowest(pose)).max() < 1e-5


def test_transition_jerk_and_pooled_skating_by_hand():
    from eval.metrics import foot_skating
    from eval.suites.dogcode_table1 import _crossings, pooled_skating, transition_jerk

    t = np.arange(60) / 20.0
    points = np.zeros((60, 2, 3))
    points[:, :, 0] = (t**3)[:, None]  # x = t^3: jerk 6 m/s^3 everywhere, exactly by third differences
    (jerk,) = transition_jerk(points, np.array([30]), 20)
    assert jerk["time_s"] == 1.5 and jerk["mean_jerk"] == pytest.approx(6.0) and jerk["peak_jerk"] == pytest.approx(6.0)
    points[31, 0, 0] += 0.01  # a 1 cm pop of one point: 1 cm x 20^3 x 3 (the largest third difference) / 2 points
    assert transition_jerk(points, np.array([30]), 20)[0]["peak_jerk"] == pytest.approx(6.0 + 0.01 * 8000 * 3 / 2)
    sitting = np.r_[np.zeros(10), np.ones(5), np.zeros(30), np.ones(15)]
    assert _crossings(sitting, 0.5).tolist() == [10, 45]  # the one 5 frames after the first is within 1 s: dropped
    still = np.zeros((40, 1, 3))
    sliding = np.zeros((20, 1, 3))
    sliding[:, 0, 0] = np.arange(20) * 0.1  # 2 m/s on the ground: every frame slides
    assert pooled_skating([still], 20) == foot_skating(still, 20) == 0.0
    assert pooled_skating([still, sliding], 20) == pytest.approx(20 / 60)  # by contact frames, not clip by clip


def test_checkpoint_round_trip_is_strict_and_exact(trained, data, tmp_path):
    cfg, dog, _, clips, _ = data
    from model_zoo.dogcode.training import TrainingLog

    record = TrainingLog(steps=[0], losses=[{"rec": 1.0, "total": 1.0}], seconds=1.0)
    path = save_checkpoint(
        METHOD,
        trained.model,
        tmp_path / "dogcode",
        record,
        {"dog_windows": 1, "intermediate_windows": 1, "human_clips": []},
        preset="budget",
        dataset_revisions={"motionhub/dog-mocap": "0" * 40},
    )
    assert {"config.json", "model.safetensors", "README.md"} <= {p.name for p in path.iterdir()}
    assert "cc-by-nc-4.0" in (path / "README.md").read_text()
    loaded = load_model(path)
    x = trained.i[:2]
    trained.model.eval()
    with torch.no_grad():
        a, b = trained.model.map_front(x), loaded.map_front(x)
    assert all(torch.allclose(u, v) for u, v in zip(a, b))
    # strict: a weight the model does not have is refused, not ignored
    from safetensors.torch import load_file, save_file

    weights = load_file(path / "model.safetensors")
    save_file({**weights, "unknown.weight": torch.zeros(1)}, path / "model.safetensors")
    with pytest.raises(RuntimeError, match="unknown.weight|Unexpected"):
        load_model(path)


def test_last_frame_decoding_is_the_full_windows_last_frame(trained):
    """The online path decodes only the last latent frames (``map_last_frame``): exactly the same frame."""
    model = trained.model.eval()
    with torch.no_grad():
        front, rear = model.map_front(trained.i[:4])
        last_front, last_rear = model.map_last_frame(trained.i[:4])
    assert torch.allclose(last_front, front[:, -1], atol=1e-6) and torch.allclose(last_rear, rear[:, -1], atol=1e-6)


def test_streamed_encoder_is_the_windowed_one_as_windows_move_on(trained):
    """E^I kept from update to update (``EncoderStream``) gives the windowed encoder's last frame, for windows that
    move on by one frame, a few, or more than the stream keeps (computed anew), and before a whole window."""
    model = trained.model.eval()
    sequence = trained.i[:12].reshape(-1, trained.i.shape[-1])  # 720 real R frames
    rng = np.random.default_rng(0)
    streams, ends = [EncoderStream() for _ in range(3)], [0, 20, 61]
    with torch.no_grad():
        for _ in range(60):
            new = [int(rng.choice([1, 1, 1, 2, 3, 31])) for _ in streams]
            ends = [e + n for e, n in zip(ends, new)]
            windows = torch.stack([sequence[np.clip(np.arange(e - 59, e + 1), 0, None)] for e in ends])
            front, rear = model.map_front(windows)
            got_front, got_rear = model.map_last_frame(
                windows, streams, [e + 1 for e in ends]
            )  # frames taken in: 0 .. e
            assert torch.allclose(got_front, front[:, -1], atol=1e-5) and torch.allclose(
                got_rear, rear[:, -1], atol=1e-5
            )
    assert max(ends) < len(sequence)


# -- mapping ---------------------------------------------------------------------------------------
def test_mapper_gives_20fps_dog_motion_and_pads_short_input_as_online(trained, data):
    cfg, dog, _, _, test = data
    mapper = Mapper(trained.model.eval(), dog.skeleton)
    clip = test[0]
    out = mapper.map(clip.positions, clip.rotations, clip.fps)
    assert out.fps == 20 and out.poses.shape == (len(clip.positions), 129) and np.isfinite(out.poses).all()
    motion = dog_motion_to_motion(out, dog.skeleton)
    assert motion.num_frames == len(out.poses)
    short = mapper.map(clip.positions[:30], clip.rotations[:30], 20.0)  # half a window
    assert short.poses.shape == (30, 129) and np.isfinite(short.poses).all()
    # the networks (and grounding) of a padded offline input against the live path's window; planting left out, as
    # it differs by design (offline it sees the stance's future, live it cannot)
    unplanted = Mapper(trained.model.eval(), dog.skeleton, plant=False).map(
        clip.positions[:30], clip.rotations[:30], 20.0
    )
    online = OnlineMapper(Mapper(trained.model.eval(), dog.skeleton, plant=False), background=False)
    for k in range(30):
        online.push(k / 20.0, clip.positions[k], clip.rotations[k])
    online.update()  # its window: the first frame standing for the 30 frames before it, as offline pads
    assert np.abs(online._target - unplanted.poses[-1]).max() < 1e-3
    with pytest.raises(MotionValueError, match="at least 2"):
        mapper.map(clip.positions[:1], clip.rotations[:1], 20.0)


def test_mapped_dog_stands_on_its_lowest_paw(trained, data):
    """The networks' poses are grounded; the planting after them may then lift a rear paw into a swing while no other
    paw is down (0.2-0.6 % of the frames: planting.py)."""
    cfg, dog, _, clips, test = data
    mapper = Mapper(trained.model.eval(), dog.skeleton, plant=False)
    walk = next(c for c in clips + test if "walk_normal" in c.clip)
    world = dog_motion_to_motion(mapper.map(walk.positions, walk.rotations, walk.fps), dog.skeleton).positions()
    tips = world[:, [dog.skeleton.index(n) for n in PAW_TIPS]]
    assert np.abs(tips[..., 2].min(axis=1) - mapper.rest_height).max() < 1e-6


def test_planting_puts_the_paws_down_with_the_human_feet_and_holds_them(data):
    """R's walk with the body lowered 3 cm (paws in the ground): planted paws go back onto it and stay where they landed."""
    cfg, dog, retargeter, clips, test = data
    walk = next(c for c in clips + test if "walk_normal" in c.clip)
    r = retargeter.retarget(walk.positions, walk.rotations, walk.fps)
    planter = PawPlanter(dog.skeleton, retargeter.names, Mapper(None, dog.skeleton, dog.neutral).rest_height)
    sunk = r.poses.copy()
    sunk[:, -1] -= 0.03
    out = planter.plant(sunk, r.planted, r.root_xy, r.heading)

    def front_tips(poses):
        motion = DogMotion(20, poses, r.root_xy, r.heading, r.sitting, retargeter.names, r.planted)
        return dog_motion_to_motion(motion, dog.skeleton).positions()[:, [dog.skeleton.index(n) for n in PAW_TIPS[:2]]]

    tips, sunk_tips = front_tips(out), front_tips(sunk)
    full = planter.weights(r.planted) == 1.0
    assert r.planted.mean() > 0.3 and np.abs(tips[..., 2][full] - planter.rest_height).max() < 1e-6
    swinging = planter.weights(r.planted) == 0.0
    assert (tips[..., 2][swinging] >= sunk_tips[..., 2][swinging] - 1e-6).all()  # a swing is lifted, never lowered
    held = full[1:] & full[:-1]
    step = np.linalg.norm(np.diff(tips[..., :2], axis=0), axis=-1)
    swinging = ~r.planted[1:] & ~r.planted[:-1]
    assert np.percentile(step[held], 25) < 1e-9  # held where it landed,
    assert np.median(step[held]) < 0.2 * np.median(
        step[swinging]
    )  # but a stance longer than the leg's reach slides at its end
    for side in range(2):  # each step between two plants clears the ground, the paw up while its foot is
        runs = _runs(r.planted[:, side])
        steps = [(a, b) for k, (a, b, down) in enumerate(runs[1:-1], 1) if not down and b - a <= planter.max_swing]
        assert len(steps) >= 5
        assert all(tips[a:b, side, 2].max() >= planter.rest_height + 0.85 * planter.swing_lift for a, b in steps)
    assert np.array_equal(
        planter.reach(out, np.zeros((len(out), 2, 3)), np.zeros((len(out), 2))), out
    )  # no pull, no change
    windows = np.stack(
        [r.planted[k : k + 60] for k in range(len(r.planted) - 60)]
    )  # online: the last frame of each window
    assert np.array_equal(planter.last_weights(windows), [planter.weights(w)[-1] for w in windows])


def test_a_paw_held_while_the_body_moved_on_goes_back_without_a_jump():
    """The network's paw 5 cm up, moving 2 cm a frame; planted over frames 10-19, it is held where it touched down
    (18 cm behind the network's at the end) and goes back over ceil(0.18 / 0.05) = 4 frames, its height over 2."""
    frames = np.arange(40)
    world = np.stack([0.02 * frames, np.zeros(40), np.full(40, 0.05)], axis=-1)[:, None]  # (T, 1 paw, 3)
    planted = ((frames >= 10) & (frames < 20))[:, None]
    held, pull = _held(world, planted, 0.0, blend_frames=2, step=0.05)
    assert np.allclose(held[10:20, 0], [0.2, 0.0, 0.0])
    assert np.allclose(held[24:, 0], world[24:, 0]) and not np.allclose(held[23, 0, 0], world[23, 0, 0])
    assert np.allclose(held[22:, 0, 2], 0.05) and held[21, 0, 2] < 0.05  # down exactly while planted, +- 2 frames
    move = np.abs(np.diff(held[:, 0, 0]))
    assert move.max() < 1.5 * (0.05 + 0.02)  # smoothstep: at most 1.5 x the average
    assert pull[8:24, 0].all() and not pull[:8, 0].any() and not pull[24:, 0].any()  # touched down where it was


def test_stances_fill_short_swings_and_drop_short_stances():
    down = np.array([1, 1, 0, 1, 1, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1, 0], dtype=bool)[:, None]
    out = stances(down, min_stance=2, min_swing=2)[:, 0].astype(int)
    # the one-frame swing at 2 is filled; the one-frame stance at 8 dropped; the swing at the end is not between stances
    assert out.tolist() == [1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 0]


def test_rear_paws_step_instead_of_sliding_on_a_real_walk(data):
    """R's walk keeps the neutral rear body, so its rear paws slide along with the root: stepped, they stand still
    through each stance, rise through each swing, and the front legs are left as they were."""
    cfg, dog, retargeter, clips, test = data
    walk = next(c for c in clips + test if "walk_normal" in c.clip)
    r = retargeter.retarget(walk.positions, walk.rotations, walk.fps)
    rest = Mapper(None, dog.skeleton, dog.neutral).rest_height
    stepper = RearStepper(dog.skeleton, retargeter.names, rest)
    out = stepper.step(r.poses, r.root_xy, r.heading, cfg.fps)

    def rear_tips(poses):
        motion = DogMotion(cfg.fps, poses, r.root_xy, r.heading, r.sitting, retargeter.names, r.planted)
        return dog_motion_to_motion(motion, dog.skeleton).positions()[:, [dog.skeleton.index(n) for n in PAW_TIPS[2:]]]

    before, after = rear_tips(r.poses), rear_tips(out)
    fk = pose_fk(dog.skeleton, r.poses)
    targets = fk[0][:, stepper.planter.joints[3]] + np.array([0.05, -0.03, 0.02])
    swept, (positions, world) = stepper.sweep(r.poses, targets, fk)  # its FK, without FK: the leg turned as a whole
    assert all(np.allclose(a, b, atol=1e-9) for a, b in zip(pose_fk(dog.skeleton, swept), (positions, world)))
    hip, tip = stepper.planter.joints[0], stepper.planter.joints[3]
    pointing = np.cross(positions[:, tip] - positions[:, hip], targets - positions[:, hip])
    assert np.abs(pointing).max() < 1e-9  # the tip on the line from the hip to the target
    speed = np.linalg.norm(np.diff(before[..., :2], axis=0), axis=-1) * cfg.fps
    assert np.median(speed) > 0.5 and np.ptp(before[..., 2]) < 1e-6  # slid along the ground
    front = front_columns(retargeter.names)
    assert np.array_equal(out[:, front], r.poses[:, front])
    step = np.linalg.norm(np.diff(after[..., :2], axis=0), axis=-1)
    grounded = np.abs(after[..., 2] - rest) < 1e-6
    held = grounded[1:] & grounded[:-1]
    assert 0.4 < held.mean() < 0.8 and step[held].max() < 1e-6  # still on the ground about the duty (0.6) of the way
    assert not (~grounded).all(axis=1).any()  # the two rear paws take turns: never both in the air
    for side in range(2):  # each swing rises to the lift above the ground
        flying = ~grounded[:, side]
        edges = np.flatnonzero(np.diff(flying.astype(int))) + 1
        swings = [run for run in np.split(np.arange(len(flying)), edges) if flying[run[0]]]
        assert len(swings) >= 5 and all(after[run, side, 2].max() > rest + 0.05 for run in swings)


def test_online_mapper_updates_and_inertializes(trained, data):
    cfg, dog, _, _, test = data
    online = OnlineMapper(
        Mapper(trained.model.eval(), dog.skeleton), background=False
    )  # the test drives update() itself
    clip = test[0]
    assert online.pose() is None and not online.update()
    for k in range(70):
        online.push(k / 20.0, clip.positions[k], clip.rotations[k])
    assert online.update()
    first = online.pose()
    for k in range(70, 80):
        online.push(k / 20.0, clip.positions[k], clip.rotations[k])
    online.update()
    target = online._target
    shown = online.pose()
    jump = np.abs(target - first).max()
    assert jump > 1e-3  # ten new frames move the target
    assert np.abs(shown - first).max() < jump + 1e-6  # the new target is reached smoothly, not in a jump
    assert np.abs(shown - target).max() > 0.5 * jump  # just after the update the pose is still near the old one
    time.sleep(0.6)  # 6 half-lives
    assert np.abs(online.pose() - target).max() < 0.05 * max(np.abs(target - first).max(), 1e-3) + 1e-3
    with pytest.raises(MotionValueError, match="not after"):
        online.push(1.0, clip.positions[0], clip.rotations[0])


def test_online_heading_unwraps_as_numpy_does_through_whole_turns():
    """A user spinning round (22 turns, one step of exactly half a turn): each live step is np.unwrap's of the
    previous heading and the new frames, bit for bit, and the headings so continued are the whole sequence's."""
    spin = np.arctan2(np.sin(np.cumsum(np.full(200, 0.7))), np.cos(np.cumsum(np.full(200, 0.7))))
    spin[50] = spin[49] + np.pi
    for chunk in (1, 3):
        got = [np.unwrap(spin[:1])]
        for a in range(1, len(spin), chunk):
            got.append(_unwrap_after(float(got[-1][-1]), spin[a : a + chunk]))
            assert np.array_equal(got[-1], np.unwrap(np.concatenate([got[-2][-1:], spin[a : a + chunk]]))[1:])
        assert np.abs(np.concatenate(got) - np.unwrap(spin)).max() < 1e-9


def test_online_retargeter_is_r_of_the_sequence_so_far_frame_by_frame(data):
    """On the real sitting clip (sits down, stands up, sits again): each online frame is R's last frame of the clip
    up to it, whether frames come one or three at a time; the sitting state, floor and smoothing carry over."""
    cfg, dog, retargeter, clips, test = data
    clip = next(c for c in test if c.clip == "cmu_subject14/14_30")
    n = len(clip.positions)
    prefixes = [retargeter.retarget(clip.positions[: k + 1], clip.rotations[: k + 1], clip.fps) for k in range(n)]
    want = {
        key: np.stack([getattr(r, key)[-1] for r in prefixes])
        for key in ("poses", "planted", "sitting", "heading", "root_xy")
    }
    for chunk in (1, 3):
        online = OnlineRetargeter(retargeter, clip.fps)
        got = [
            online.step(clip.positions[a : a + chunk], clip.rotations[a : a + chunk])
            for a in range(0, n - n % chunk, chunk)
        ]
        for key in want:
            frames = np.concatenate([getattr(r, key) for r in got])
            assert (
                frames.shape == want[key][: len(frames)].shape
                and np.abs(frames.astype(float) - want[key][: len(frames)]).max() < 1e-9
            ), key
    assert len(np.flatnonzero(np.diff(prefixes[-1].state))) >= 3  # the carry went through the switches


def test_online_updates_follow_the_sessions_20fps_clock(trained, data):
    """Tracker frames at 60 Hz and in jittered bursts: one update per 20 fps frame completed, each on the window
    of R's frames of the session's clock (the 60 Hz frames, linear between the clip's, give back the clip's frames)."""
    cfg, dog, retargeter, clips, test = data
    clip, mapper = test[0], Mapper(trained.model.eval(), dog.skeleton)
    at_60 = OnlineMapper(mapper, background=False)
    updates = 0
    for k in range(3 * 80):
        j, w = divmod(k, 3)
        pos = clip.positions[j] + (clip.positions[j + 1] - clip.positions[j]) * w / 3
        updates += (
            at_60.push(0.5 + k / 60.0, pos, clip.rotations[j] if w == 0 else clip.rotations[j + 1]) and at_60.update()
        )
    assert updates == 80 and at_60.updates == 80
    r = OnlineRetargeter(mapper.retargeter, 20.0).step(clip.positions[:80], clip.rotations[:80])
    assert np.abs(at_60._front - r.poses[-60:, mapper.front]).max() < 1e-6  # float32, as the networks read it
    want = mapper.map_last(r.poses[None, -60:, mapper.front], r.poses[-1:], r.planted[None, -60:])[0]
    assert np.abs(at_60._target - want).max() < 1e-9
    bursts = OnlineMapper(mapper, background=False)
    times = np.cumsum(np.random.default_rng(0).uniform(0.01, 0.16, 60))
    due = [bursts.push(t, clip.positions[k], clip.rotations[k]) for k, t in enumerate(times)]
    assert (
        sum(due)
        == sum(
            np.floor((t - times[0]) * 20 + 1e-6) > np.floor((s - times[0]) * 20 + 1e-6)
            for s, t in zip(times, times[1:])
        )
        + 1
    )
    assert bursts.update() and not bursts.update()  # one update for everything made since the last


def test_online_mapper_updates_in_its_own_thread(trained, data):
    cfg, dog, _, _, test = data
    online = OnlineMapper(Mapper(trained.model.eval(), dog.skeleton))
    clip = test[0]
    try:
        for k in range(30):
            online.push(k / 20.0, clip.positions[k], clip.rotations[k])
            time.sleep(0.01)
        deadline = time.monotonic() + 5.0
        while online.pose() is None or online.updates < 1 or online._pending:
            assert time.monotonic() < deadline, "the session's thread made no update"
            time.sleep(0.01)
        assert np.isfinite(online.pose()).all()
    finally:
        online.close()
    assert not online._thread.is_alive()


def _check_the_ablations_differ(store, data) -> None:
    """NoCB has no FSQ, NoR reads the human's chains (and needs them), OnlineMapper refuses NoR."""
    from model_zoo.dogcode.method import repo_id

    _, dog, _, clips, test = data
    models = {v: load_model(store.model_dir(repo_id(v))) for v in ("ours", "nocb", "nor", "nornocb")}
    assert all(models[v].intermediate.fsq is not None and models[v].dog.fsq is not None for v in ("ours", "nor"))
    assert all(models[v].intermediate.fsq is None and models[v].dog.fsq is None for v in ("nocb", "nornocb"))
    walk = next(c for c in clips + test if "walk_normal" in c.clip)
    nor = Mapper(models["nor"].eval(), dog.skeleton)
    with pytest.raises(MotionValueError, match="pass body"):
        nor.map(walk.positions, walk.rotations, walk.fps)
    with pytest.raises(MotionValueError, match="reads the human body"):
        OnlineMapper(nor, background=False)
    still = np.repeat(walk.body[:1], len(walk.body), axis=0)  # the same trackers, a body that does not move
    # (NoRNoCB: a few-step model's FSQ codes are all the same code, whatever its input, so NoR's output cannot show it)
    nornocb = Mapper(models["nornocb"].eval(), dog.skeleton)
    moving = nornocb.map(walk.positions, walk.rotations, walk.fps, body=walk.body).poses
    assert np.abs(moving - nornocb.map(walk.positions, walk.rotations, walk.fps, body=still).poses).max() > 1e-3
    ours = Mapper(models["ours"].eval(), dog.skeleton)
    assert np.array_equal(
        ours.map(walk.positions, walk.rotations, walk.fps).poses,
        ours.map(walk.positions, walk.rotations, walk.fps, body=still).poses,
    )  # Ours reads R's output, never the body


def test_table1_suite_writes_the_table_and_a_report(real_store, data, tmp_path):
    """The suite end to end on tiny checkpoints: the structure of results.json, not the figures."""
    import json

    from eval.reports import write_report
    from eval.suites.datasets import DatasetsSuiteConfig, datasets_suite
    from eval.suites.dogcode_table1 import METHODS, ROWS, dogcode_table1
    from hub.dog import PAW_TIPS
    from model_zoo.dogcode.configuration import VARIANTS
    from model_zoo.dogcode.method import repo_id
    from model_zoo.dogcode.training import train
    from tests.conftest import HUMAN_CLIPS, copy_store

    store = copy_store(real_store, tmp_path / "hub")  # the suites and the checkpoints write into it
    datasets_suite(store, DatasetsSuiteConfig(max_samples=2000, max_window_samples=500, max_iter=20))
    for variant in VARIANTS:  # the test store's one "active" clip is the held-out style
        cfg = preset("budget", variant=variant, **{**TINY, "steps": 4, "rear_steps": 2, "test_styles": ("active",)})
        model, record, info = train(
            cfg, store.dataset_dir("motionhub/dog-mocap"), store.dataset_dir("motionhub/human-vr-tracks")
        )
        save_checkpoint(
            METHOD, model, store.model_dir(repo_id(variant)), record, info, preset="test", dataset_revisions={}
        )
    _check_the_ablations_differ(store, data)
    before = (store.model_dir("motionhub/dogcode") / "README.md").read_text()
    result = dogcode_table1(store)
    assert (store.model_dir("motionhub/dogcode") / "README.md").read_text() == before  # cards only when asked
    table = result.results["table"]
    assert set(table) == set(ROWS) and all(set(v) == set(METHODS) for v in table.values())
    assert all(np.isfinite(x) for v in table.values() for x in v.values())
    assert set(result.results["test_clips"]) == set(DogCodeConfig().test_clips) & set(HUMAN_CLIPS)
    assert set(result.results["checkpoints"]) >= {repo_id(v) for v in VARIANTS}
    for key in ("synchrony_ours", "synchrony_ik", "synchrony_ours_networks_only"):
        assert set(result.results[key]) == {"left", "right"}
    assert result.results["synchrony_ik"]["left"]["precision"] >= 0.9  # R alone steps with the human on the real walk
    held = result.results["held_out_styles"]
    assert held["styles"] == ["active"] and held["clips"] == 1 and set(held["table"]) == set(ROWS)
    assert all(set(v) == {"IK", "Ours"} for v in held["table"].values())
    assert set(held["synchrony_ours"]) == set(held["synchrony_ours_networks_only"]) == {"left", "right"}
    assert "held-out styles: left and right synchrony within 0.05" in result.checks
    assert set(result.results["walks_ratios_ours_over_ik"]) == set(ROWS)  # the test walk, compared like with like
    assert held["walks_ratios_ours_over_ik"] is None and not any("walks" in c for c in result.checks)  # it waves
    skating = result.results["foot_skating"]
    assert set(skating["ours_per_paw"]) == set(skating["dog_mocap_per_paw"]) == set(PAW_TIPS)
    transitions = result.results["transitions"]  # cmu_subject14/14_30 sits down and stands up
    assert {j["clip"] for j in transitions["ours"]} == {"cmu_subject14/14_30"}
    assert all(j["peak_jerk"] >= j["mean_jerk"] > 0 for j in transitions["ours"] + transitions["dog_mocap"])
    assert result.results["checkpoints"]["motionhub/dogcode"] == content_revision(store.model_dir("motionhub/dogcode"))
    from model_zoo.registry import method_of_repo, refresh_card

    for repo, evaluation in result.evaluations.items():  # what `motionhub eval run dogcode-table1 --write-cards` does
        refresh_card(method_of_repo(repo), store.model_dir(repo), evaluation)
    card = (store.model_dir("motionhub/dogcode") / "README.md").read_text()
    assert (
        "## Evaluation" in card
        and f"| full pose | {table['full_pose']['Ours']:.2f} | {table['full_pose']['IK']:.2f} |" in card
    )
    import yaml

    index = yaml.safe_load(card.split("---")[1])["model-index"][0]
    metrics = {m["type"]: m["value"] for m in index["results"][0]["metrics"]}
    assert index["name"] == "motionhub/dogcode" and metrics["gmm-mahalanobis-full-pose"] == round(
        table["full_pose"]["Ours"], 3
    )
    paths = write_report(result, tmp_path / "table1", command="motionhub eval run dogcode-table1")
    saved = json.loads(paths["json"].read_text())["results"]
    assert saved["table"]["full_pose"]["IK"] == pytest.approx(table["full_pose"]["IK"])
    assert paths["rrd"].stat().st_size > 0
    from hub.rerun_views import layout_problems, read_back

    assert layout_problems(paths["rrd"]) == []
    views = {v["origin"]: v["name"] for v in read_back(paths["rrd"])[0]}
    assert views["metrics/half_pose"] == "dog-gmm-half-pose score [Mahalanobis] (lower is more natural)"
