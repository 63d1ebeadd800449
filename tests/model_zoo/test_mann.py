"""ADHERENT's MANN: the feature layout on hand-built trajectories, the expert blend, the checkpoint with its
normalisation, training on real iCub retargets, the numpy and ONNX steps, the eval suite."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from hub.errors import ConfigError
from model_zoo.mann.configuration import MannConfig, preset
from model_zoo.mann.features import WINDOW, X_SLICES, Y_SLICES, EpisodeFrames, episode_xy, valid_frames
from model_zoo.mann.modeling import MANN, ExpertLayer

TINY = {"hidden": 64, "gating_hidden": 16, "epochs": 2, "batch_size": 64, "candidates": 1}


def _straight_walk(n: int = 200, speed: float = 0.5, heading: float = 0.0) -> EpisodeFrames:
    """A base moving at ``speed`` m/s along ``heading``, facing it, every joint at 0.01 rad more per frame."""
    d = np.array([np.cos(heading), np.sin(heading)])
    t = np.arange(n) * 0.02
    positions = np.column_stack([np.outer(t * speed, d), np.full(n, 0.6)])
    joints = np.tile(np.arange(n)[:, None] * 0.01, (1, 32))
    return EpisodeFrames(joints, positions, np.tile(d, (n, 1)), np.tile(d, (n, 1)))


def test_the_feature_layout_of_a_straight_walk():
    x, y, frames = episode_xy(_straight_walk())
    assert x.shape == (len(frames), 137) and y.shape == (len(frames), 103)
    assert frames[0] == 50 and frames[-1] == 200 - 63  # the window of i + 1 and its last velocity inside
    i = 0
    offsets = WINDOW * 0.02 * 0.5  # metres along the facing at 0.5 m/s
    past = np.column_stack([offsets[:6], np.zeros(6)]).ravel()
    future = np.column_stack([offsets[6:], np.zeros(6)]).ravel()
    assert np.allclose(x[i, X_SLICES["past_positions"]], past) and np.allclose(
        x[i, X_SLICES["future_positions"]], future
    )
    assert np.allclose(x[i, X_SLICES["past_facings"]], np.tile([1.0, 0.0], 6))
    assert np.allclose(x[i, X_SLICES["future_velocities"]], np.tile([0.5, 0.0], 6))
    assert np.isclose(x[i, 72], 1.1)  # 2.2 s at 0.5 m/s through the 12 window positions
    assert np.allclose(x[i, X_SLICES["joints"]], 49 * 0.01) and np.allclose(x[i, X_SLICES["joint_velocities"]], 0.5)
    assert np.allclose(y[i, Y_SLICES["future_positions"]], future)  # in the frame of i + 1: the same walk
    assert np.allclose(y[i, Y_SLICES["joints"]], 50 * 0.01) and np.allclose(y[i, Y_SLICES["joint_velocities"]], 0.5)
    assert np.allclose(y[i, Y_SLICES["base_velocity"]], [0.5, 0.0]) and np.isclose(y[i, 102], 0.0)


def test_features_are_those_of_the_local_frame_whatever_the_heading():
    """The same walk heading 70 deg to the left gives the same x and y; a constant turn gives its yaw rate."""
    a, b = episode_xy(_straight_walk())[:2], episode_xy(_straight_walk(heading=np.radians(70)))[:2]
    assert np.allclose(a[0], b[0], atol=1e-9) and np.allclose(a[1], b[1], atol=1e-9)
    n, rate = 200, 0.5  # rad/s, turning in place
    yaw = np.arange(n) * 0.02 * rate
    d = np.column_stack([np.cos(yaw), np.sin(yaw)])
    _, y, _ = episode_xy(EpisodeFrames(np.zeros((n, 32)), np.zeros((n, 3)), d, d))
    assert np.allclose(y[:, 102], rate) and np.allclose(y[:, Y_SLICES["base_velocity"]], 0.0)
    assert len(valid_frames(112)) == 0 and episode_xy(EpisodeFrames(*(np.zeros((100, k)) for k in (32, 3, 2, 2))))[
        0
    ].shape == (0, 137)


def test_a_sideways_walk_to_the_left_is_positive_local_y():
    """The local frame's y is the robot's left (DESIGN.md: X forward, Y left): a base stepping to the world's left
    while facing +x has its velocities, and its future positions, on +y."""
    n, speed = 200, 0.3
    t = np.arange(n) * 0.02
    positions = np.column_stack([np.zeros(n), t * speed, np.full(n, 0.6)])
    forward = np.tile([1.0, 0.0], (n, 1))
    x, y, _ = episode_xy(EpisodeFrames(np.zeros((n, 32)), positions, forward, forward))
    assert np.allclose(x[0, X_SLICES["future_velocities"]], np.tile([0.0, speed], 6))
    assert np.allclose(y[:, Y_SLICES["base_velocity"]], [0.0, speed])
    future = x[0, X_SLICES["future_positions"]].reshape(6, 2)
    assert np.allclose(future[:, 0], 0.0) and (np.diff(future[:, 1]) > 0).all()


def test_the_gating_softmax_blends_every_expert_in_torch_and_numpy():
    """omega is the softmax of the gating network's logits (a mixture, not a choice of one expert), in the torch
    forward and in the numpy step alike; every expert has a share."""
    from model_zoo.mann.inference import NumpyMANN

    torch.manual_seed(3)
    model = MANN(preset("budget", **TINY).to_dict()).eval()
    model.set_normalisation(torch.randn(137), torch.rand(137) + 0.5, torch.randn(103), torch.rand(103) + 0.5)
    x = torch.randn(64, 137) * model.x_std + model.x_mean
    with torch.no_grad():
        expected = torch.softmax(model.gating(model.normalise_x(x)), dim=-1).numpy()
        _, omega = model.predict(x)
    assert np.allclose(omega.numpy(), expected, atol=1e-6)
    assert np.allclose(np.stack([NumpyMANN(model).predict(row)[1] for row in x.numpy()]), expected, atol=1e-6)
    assert (expected > 1e-3).all() and expected.max(axis=1).mean() < 0.9


def test_a_blended_layer_is_the_explicit_mixture_of_its_experts():
    torch.manual_seed(0)
    layer = ExpertLayer(4, 7, 5)
    with torch.no_grad():
        layer.bias.normal_()
    h, omega = torch.randn(3, 7), torch.softmax(torch.randn(3, 4), dim=1)
    weights, biases = layer.blended(omega)
    explicit = torch.einsum("boi,bi->bo", weights, h) + biases
    assert torch.allclose(layer(h, omega), explicit, atol=1e-6)
    k = int(torch.argmax(omega[0]))
    one_hot = torch.nn.functional.one_hot(torch.tensor([k]), 4).float()
    assert torch.allclose(layer(h[:1], one_hot), h[:1] @ layer.weight[k].T + layer.bias[k], atol=1e-6)


def test_a_residual_block_is_the_previous_frame_plus_the_network_output():
    """With ``residual``, y's joint block is x's previous joints plus what the layers give, in physical units: a model
    whose last layer outputs zero predicts exactly the previous frame (and the mean elsewhere)."""
    torch.manual_seed(2)
    for residual, carried in (("positions", ("joints",)), ("positions+velocities", ("joints", "joint_velocities"))):
        model = MANN(preset("budget", **TINY, residual=residual).to_dict()).eval()
        model.set_normalisation(torch.randn(137), torch.rand(137) + 0.5, torch.randn(103), torch.rand(103) + 0.5)
        with torch.no_grad():
            model.layers[-1].weight.zero_()
            model.layers[-1].bias.zero_()
            x = torch.randn(3, 137)
            y = model.predict(x)[0]
        for block in ("joints", "joint_velocities"):
            expected = x[:, X_SLICES[block]] if block in carried else model.y_mean[Y_SLICES[block]].expand(3, -1)
            assert torch.allclose(y[:, Y_SLICES[block]], expected, atol=1e-5)
    with pytest.raises(Exception, match="residual"):
        MannConfig(residual="velocities")
    from model_zoo.mann.configuration import variant_of
    from model_zoo.mann.method import repo_id

    cfg = preset("budget", "residual")
    assert (
        cfg.residual == "positions"
        and cfg.split == "episodes"
        and repo_id(variant_of(cfg)) == "motionhub/mann-icub-residual"
    )
    assert variant_of(preset("budget", "tail")) == "tail" and preset("budget").residual == "none"


def test_input_dropout_reaches_only_the_input_of_both_networks():
    """With input_dropout 0 and dropout 0.9, in training mode x passes intact into both networks' first layers while
    the hidden activations are dropped; without input_dropout the input is dropped as well."""
    torch.manual_seed(0)
    x = torch.randn(64, 137)
    for input_dropout, input_kept in ((0.0, True), (None, False)):
        model = MANN(MannConfig(dropout=0.9, input_dropout=input_dropout).to_dict()).train()
        seen: list[torch.Tensor] = []
        for first in (model.gating[1], model.layers[0]):
            first.register_forward_hook(lambda m, args, out, seen=seen: seen.append(args[0]))
        model(x)
        assert all(torch.equal(s, x) for s in seen) == input_kept
    assert model.dropout.p == 0.9


def test_the_checkpoint_stores_its_normalisation_and_loads_strictly(tmp_path):
    model = MANN(preset("budget", **TINY).to_dict())
    rng = np.random.default_rng(0)
    stats = rng.normal(size=137), rng.uniform(0.5, 2, 137), rng.normal(size=103), rng.uniform(0.5, 2, 103)
    stats[1][10:12] = 0.0  # the present base position has no spread: std 0 becomes 1
    model.set_normalisation(*stats)
    model.save_pretrained(tmp_path / "mann")
    again = MANN.from_pretrained(str(tmp_path / "mann"), strict=True).eval()
    assert torch.equal(again.x_std, model.x_std) and float(again.x_std[10]) == 1.0
    assert MannConfig.from_dict(again.config) == MannConfig.from_dict(model.config) == preset("budget", **TINY)
    x = torch.as_tensor(rng.normal(size=(4, 137)), dtype=torch.float32)
    with torch.no_grad():
        assert torch.allclose(model.eval().predict(x)[0], again.predict(x)[0])


def test_the_start_state_is_a_start_nearest_the_median_posture_else_a_standing_sample():
    from model_zoo.mann.data import Samples
    from model_zoo.mann.training import start_state

    rng = np.random.default_rng(3)
    x = rng.normal(size=(8, 137))
    x[:3, :24] = 0.01  # three samples stand still over the whole window
    x[:3, X_SLICES["joints"]] = [[0.0] * 32, [0.1] * 32, [0.3] * 32]
    x[1, X_SLICES["joint_velocities"]] = 0.5
    samples = Samples(x, np.zeros((8, 103)), np.zeros(8, int), np.arange(8))
    joints, velocities = start_state(samples)  # no starts: the standing sample nearest the median
    assert np.allclose(joints, 0.1) and np.allclose(velocities, 0.5)
    x[5:, :12] = 0.01  # three starts: a still past, a future that leaves (the others move)
    x[5:, X_SLICES["joints"]] = [[0.7] * 32, [0.9] * 32, [0.8] * 32]
    x[7, X_SLICES["joint_velocities"]] = 0.2
    joints, velocities = start_state(Samples(x, np.zeros((8, 103)), np.zeros(8, int), np.arange(8)))
    assert np.allclose(joints, 0.8) and np.allclose(velocities, 0.2)


@pytest.fixture(scope="module")
def episodes(real_store):
    from model_zoo.mann.data import load_episodes

    return load_episodes(real_store.dataset_dir("motionhub/icub-retargets"))


def test_real_episodes_give_samples_and_the_split_holds_whole_episodes_out(episodes):
    from model_zoo.mann.data import split_samples

    cfg = preset("budget")
    train, test = split_samples(episodes, cfg)
    held = {e.index for e in episodes if e.clip in cfg.test_clips}
    assert set(test.episode.tolist()) == held and not set(train.episode.tolist()) & held
    assert {e.mirrored for e in episodes if e.clip in cfg.test_clips} == {False, True}  # each clip with its mirror
    assert np.allclose(train.x[:, 34:36], [1.0, 0.0]) and np.allclose(
        train.x[:, 10:12], 0.0
    )  # the present facing, origin
    tail_train, tail_test = split_samples(episodes, MannConfig(split="tail"))
    total = sum(len(e.x) for e in episodes)
    assert len(tail_train) + len(tail_test) == total - 1 and len(tail_test) == total - int(round(total * 0.98))


def test_a_few_epochs_on_real_data_reduce_the_loss(episodes):
    from model_zoo.mann.data import split_samples
    from model_zoo.mann.training import fit

    train, test = split_samples(episodes, preset("budget"))
    model, log = fit(preset("budget", **{**TINY, "epochs": 3}), train, test)
    assert log.train_loss[-1] < log.train_loss[0] < 1.5 and np.isfinite(log.test_loss).all()
    assert torch.allclose(
        model.y_mean, torch.as_tensor(train.y.mean(axis=0), dtype=torch.float32), atol=1e-5
    )  # train split only


def test_augmentation_noises_the_previous_joints_alone():
    from model_zoo.mann.training import augmented

    torch.manual_seed(0)
    x = torch.randn(400, 137)
    assert augmented(x, preset("budget"), torch.zeros(32)) is x  # the paper: the batch as it is
    noisy = augmented(x, preset("budget", joint_noise_deg=2.0), torch.full((32,), 0.1))
    assert torch.equal(noisy[:, :73], x[:, :73]) and torch.equal(noisy[:, 105:], x[:, 105:])
    assert abs(float((noisy - x)[:, 73:105].std()) - 0.1) < 0.01


def test_the_closed_loop_score_by_hand():
    from model_zoo.mann.closed_loop import DIRECTED, SCENARIOS, TURN_IN_PLACE_DEG_S, score

    good = {k: {"speed": 0.4, "yaw_rate": 0.0} for k in DIRECTED}
    good |= {"turn_right": {"speed": 0.4, "yaw_rate": -12.0}, "turn_left": {"speed": 0.4, "yaw_rate": 12.0}}
    good |= {k: {"speed": 0.0, "yaw_rate": 0.0} for k in ("idle", "stop")}
    good |= {"turn_in_place_left": {"speed": 0.0, "yaw_rate": TURN_IN_PLACE_DEG_S}}
    good |= {"turn_in_place_right": {"speed": 0.0, "yaw_rate": -TURN_IN_PLACE_DEG_S}}
    assert set(good) == set(SCENARIOS) and score(good) == 0.0
    assert score(good | {"forward": {"speed": 0.5, "yaw_rate": 0.0}}) == 0.0  # faster than asked is no shortfall
    bad = good | {"idle": {"speed": 0.3, "yaw_rate": 10.0}, "turn_left": {"speed": 0.1, "yaw_rate": -3.0}}
    assert score(bad) == pytest.approx(0.3 + 0.1 + 0.3 + 0.2)  # drift, its spin, the slow turn, the wrong way
    # backward that stands, a left side-step to the right, a turn in place the wrong way
    worse = good | {"backward": {"speed": 0.0, "yaw_rate": 0.0}, "left": {"speed": -0.1, "yaw_rate": 0.0}}
    worse |= {"turn_in_place_left": {"speed": 0.05, "yaw_rate": -5.0}}
    assert score(worse) == pytest.approx(0.4 + 0.5 + 0.05 + 0.01 * (5.0 + TURN_IN_PLACE_DEG_S), abs=1e-3)


def test_candidates_keep_the_network_of_the_best_closed_loop_score(real_store):
    from model_zoo.mann.training import train

    cfg = preset("budget", **{**TINY, "epochs": 1, "candidates": 2})
    model, log, info = train(cfg, real_store.dataset_dir("motionhub/icub-retargets"))
    scores = [c["closed_loop_score"] for c in info["candidates"]]
    assert [c["seed"] for c in info["candidates"]] == [cfg.seed, cfg.seed + 1]
    assert info["chosen_seed"] == cfg.seed + int(np.argmin(scores)) == model.config["seed"]
    from model_zoo.mann.closed_loop import SCENARIOS

    assert set(info["candidates"][0]["closed_loop"]) == set(SCENARIOS)


@pytest.mark.parametrize("residual", ["none", "positions", "positions+velocities"])
def test_the_numpy_and_onnx_steps_match_torch(tmp_path, residual):
    import onnxruntime

    from model_zoo.mann.inference import NumpyMANN, export_onnx

    torch.manual_seed(1)
    model = MANN(preset("budget", **TINY, residual=residual).to_dict()).eval()
    model.set_normalisation(torch.randn(137), torch.rand(137) + 0.5, torch.randn(103), torch.rand(103) + 0.5)
    x = torch.randn(5, 137)
    with torch.no_grad():
        y, omega = model.predict(x)
    ours = [NumpyMANN(model).predict(row) for row in x.numpy()]
    assert np.allclose([o[0] for o in ours], y.numpy(), atol=1e-4) and np.allclose(
        [o[1] for o in ours], omega.numpy(), atol=1e-6
    )
    batch = NumpyMANN(model).predict_batch(x.numpy())
    assert np.allclose(batch[0], y.numpy(), atol=1e-4) and np.allclose(batch[1], omega.numpy(), atol=1e-6)
    session = onnxruntime.InferenceSession(
        str(export_onnx(model, tmp_path / "mann.onnx")), providers=["CPUExecutionProvider"]
    )
    onnx_y, onnx_omega = session.run(None, {"x": x.numpy()})
    assert np.allclose(onnx_y, y.numpy(), atol=1e-4) and np.allclose(onnx_omega, omega.numpy(), atol=1e-6)
    assert not model.training  # the export leaves the model as it was, without dropout
    with torch.no_grad():
        assert torch.equal(model.predict(x)[0], y)


def test_the_onnx_runtime_steps_match_numpy_and_int8_stays_close():
    """``OnnxMANN`` float32 gives numpy's numbers (one input and a batch); int8 weights move y by a small fraction of
    its spread; a residual network, an unknown network and unknown weights are refused by name."""
    from hub.errors import ConfigError, UnknownNameError
    from model_zoo.mann.inference import NumpyMANN, OnnxMANN, step_network

    torch.manual_seed(2)
    model = MANN(preset("budget", **TINY).to_dict()).eval()
    model.set_normalisation(torch.randn(137), torch.rand(137) + 0.5, torch.randn(103), torch.rand(103) + 0.5)
    x = (torch.randn(8, 137) * model.x_std + model.x_mean).numpy()
    reference = NumpyMANN(model).predict_batch(x)
    onnx_step, int8 = step_network(model, "onnx"), step_network(model, "onnx-int8")
    assert isinstance(onnx_step, OnnxMANN) and isinstance(step_network(model), NumpyMANN)
    for got in (onnx_step.predict_batch(x), [np.stack(v) for v in zip(*(onnx_step.predict(row) for row in x))]):
        assert np.allclose(got[0], reference[0], atol=1e-4) and np.allclose(got[1], reference[1], atol=1e-6)
    y, omega = int8.predict_batch(x)
    error = np.abs(y - reference[0]) / model.y_std.numpy()
    assert 0 < error.max() < 0.05 and np.abs(omega - reference[1]).max() < 0.01
    residual = MANN(preset("budget", **TINY, residual="positions").to_dict()).eval()
    with pytest.raises(ConfigError, match="residual"):
        OnnxMANN(residual)
    with pytest.raises(UnknownNameError, match="onnx-int8"):
        step_network(model, "tensorrt")
    with pytest.raises(UnknownNameError, match="int8"):
        OnnxMANN(model, "float16")


def test_train_through_the_registry_and_run_the_suite(real_store, tmp_path):
    """``motionhub models train mann`` (tiny) into a copy of the store, then ``eval run mann``: its figures' structure."""
    from eval.suites.mann_recorded import JOINT_GROUPS, mann_suite
    from model_zoo.registry import method, refresh_card, train_into_store
    from tests.conftest import copy_store

    store = copy_store(real_store, tmp_path / "hub")
    m = method("mann")
    trained = train_into_store(m, store, "episodes", m.config("budget", "episodes", TINY), "test")
    assert trained.repo_id == "motionhub/mann-icub" and (trained.path / "model.safetensors").exists()
    card = (trained.path / "README.md").read_text()  # Ponton's takes are share-alike: so is what is trained on them
    assert (
        "license: cc-by-nc-sa-4.0" in card and "ponton CC BY-NC-SA 4.0" in card and "bandai-namco CC BY-NC 4.0" in card
    )
    result = mann_suite(store)
    assert set(result.results["rmse_deg"]) == {"all", *JOINT_GROUPS} and result.results["rmse_deg_tail_split"] is None
    assert result.results["rmse_deg_residual"] is None
    baselines = result.results["rmse_deg_without_network"]
    assert set(baselines) == {"previous_frame", "previous_frame_plus_velocity"} and all(
        v["all"] > 0 for v in baselines.values()
    )
    assert set(result.results["rollouts"]) == set(preset("budget").test_clips)
    for figures in result.results["rollouts"].values():
        assert figures["seconds"] > 1 and np.isfinite(figures["base_drift_m"]["final"])
        assert len(figures["expert_weights_mean"]) == 4 and np.isclose(
            sum(figures["expert_weights_mean"]), 1.0, atol=1e-3
        )
    assert {d["path"] for d in result.skeletons} == {"world/icub_generated", "world/icub_retarget"}
    from eval.reports import write_report
    from hub.rerun_views import layout_problems

    report = write_report(result, tmp_path / "report", command="motionhub eval run mann")
    robots = {d["path"]: (d["urdf"], d["package_path"]) for d in result.skeletons}
    assert layout_problems(report["rrd"], robots) == []
    from eval.suites.mann_joypad import COURSE, generate_suite

    walked = generate_suite(store)  # the joypad course on the same checkpoint: its figures and report, not its walking
    figures = walked.results
    assert len(figures["stops"]["with_stop_rule"]) == sum(what in ("stop", "stand") for _, what, _ in COURSE)
    assert set(figures["tracking"]["per_segment"]) == {f"{t:g} s {what}" for t, what, _ in COURSE}
    assert 0 <= figures["zmp"]["fraction_inside"] <= 1 and 0 <= figures["zmp"]["controller"]["fraction_inside"] <= 1
    assert figures["training_minutes"]["by_task"] and figures["training_minutes"]["by_travel"]["sideways"] > 0
    assert set(figures["footsteps_held_out_retargets"]) >= {"forward", "backward", "sideways"} and figures["footsteps"]
    assert {o["path"] for o in walked.overlays} >= {"world/footsteps/left", "world/footsteps/right", "world/zmp"}
    report = write_report(walked, tmp_path / "walked", command="motionhub eval run generate")
    assert (
        layout_problems(
            report["rrd"], {"world/icub": (walked.skeletons[0]["urdf"], walked.skeletons[0]["package_path"])}
        )
        == []
    )
    import subprocess
    import sys
    from pathlib import Path

    motionhub = str(Path(sys.executable).with_name("motionhub"))
    export = [
        motionhub,
        "models",
        "export",
        "mann",
        "--onnx",
        "--out",
        str(tmp_path / "mann.onnx"),
        "--home",
        str(store.root),
    ]
    done = subprocess.run(export, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and "ONNX Runtime against torch" in done.stdout, done.stderr
    refresh_card(m, trained.path, result.evaluations["motionhub/mann-icub"])
    assert "model-index" in (trained.path / "README.md").read_text()
    assert (
        json.loads((trained.path / "evaluation.json").read_text())["rmse_deg"]["all"]
        == result.results["rmse_deg"]["all"]
    )


def test_walking_types_of_samples_and_their_balanced_draw():
    from model_zoo.mann.data import balanced_weights, sample_types
    from model_zoo.mann.features import X_SLICES

    def sample(end, facing_deg=0.0):  # the window's last future knot (forward, left; m) and facing there
        x = np.zeros(137)
        x[X_SLICES["future_positions"].stop - 2 : X_SLICES["future_positions"].stop] = end
        a = np.radians(facing_deg)
        x[X_SLICES["future_facings"].stop - 2 : X_SLICES["future_facings"].stop] = [np.cos(a), np.sin(a)]
        return x

    x = np.stack(
        [
            sample([0.5, 0.0]),
            sample([-0.4, 0.05]),
            sample([0.02, -0.4]),  # to the right
            sample([0.3, 0.3]),
            sample([0.05, 0.0]),  # 4 cm/s: standing
            sample([0.0, 0.0], 30.0),  # still, the facing turning: on the spot
        ]
    )
    types = sample_types(x)
    assert list(types) == ["forward", "backward", "sideways", "diagonal", "standing", "turn-in-place"]
    many = np.array(["forward"] * 90 + ["sideways"] * 10)
    assert np.allclose(balanced_weights(many, 0.0), 0.01)  # every sample alike
    even = balanced_weights(many, 1.0)
    assert np.isclose(even[:90].sum(), 0.5) and np.isclose(even[90:].sum(), 0.5)  # every type alike
    half = balanced_weights(many, 0.5)
    assert np.isclose(half[90:].sum() / half[:90].sum(), np.sqrt(10 / 90))
    with pytest.raises(ConfigError, match="type_balance"):
        preset("budget", type_balance=1.5)


def test_the_course_figures_tell_a_backward_walk_from_a_forward_one(real_store):
    """The generate suite's speed ratio on a recorded backward retarget (held out, so in the test store): about 1
    when a backward stick is asked, negative when a forward one is (what a generator that walks forward under a
    backward stick would score)."""
    from eval.suites.mann_joypad import tracking_figures
    from model_zoo.mann.data import load_episodes
    from model_zoo.mann.joypad import WalkCommand
    from model_zoo.mann.walk import GeneratedWalk

    root = real_store.dataset_dir("motionhub/icub-retargets")
    back = next(e for e in load_episodes(root) if e.clip.endswith("walk-back_happy_001") and not e.mirrored)
    n, f = len(back.frames.joints), back.frames.base_directions
    yaw = np.unwrap(np.arctan2(f[:, 1], f[:, 0]))
    seconds = (n - 1) * 0.02

    def ratio(stick):
        walk = GeneratedWalk(
            back.frames.joints, back.frames.base_positions, yaw, f, np.zeros((n, 4)), np.zeros(n, int),
            ["backward"] * n, [WalkCommand(stick)] * n, np.zeros(n, bool), [],
        )  # fmt: skip
        return tracking_figures(walk, [(0.0, seconds, "walk")])["per_segment"]["0 s walk"]["speed_ratio"]

    assert 0.5 < ratio((0.0, 1.0)) < 1.5 and ratio((0.0, -1.0)) < -0.3
