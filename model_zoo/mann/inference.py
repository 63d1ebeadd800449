"""A MANN step at batch 1 without torch, its ONNX export, and the autoregressive rollout along a recorded trajectory.

``NumpyMANN`` holds the checkpoint's weights as float32 arrays with the K experts of a layer stacked into one
matrix and the normalisations folded in (``FoldedWeights``), so a step is four products by a vector plus the small
gating layers; whether it beats torch at batch 1 here is measured in ``benchmarks/bench_mann.py``. ``OnnxMANN`` is
the same step through ONNX Runtime, in float32 or with int8 weights (``benchmarks/bench_generate.py``).

``rollout_along(model, x, steps)``: the network's own joints fed back as the next input's joint block, the
trajectory blocks taken from the recorded inputs ``x`` (ADHERENT's rollout with the future trajectory given),
returning the generated joints, the base motion it predicts and the blending coefficients per step.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from hub.errors import ConfigError, UnknownNameError
from model_zoo.mann.features import X_SLICES, Y_SLICES
from model_zoo.mann.modeling import MANN, residual_blocks

__all__ = [
    "NumpyMANN",
    "OnnxMANN",
    "NETWORKS",
    "step_network",
    "export_onnx",
    "export_onnx_checked",
    "rollout_along",
    "Rollout",
]


def _elu(v: np.ndarray) -> np.ndarray:
    """ELU in place (v is a fresh product): max(v, 0) + expm1(min(v, 0))."""
    negative = np.minimum(v, 0.0)
    np.expm1(negative, out=negative)
    np.maximum(v, 0.0, out=v)
    v += negative
    return v


def _softmax(logits: np.ndarray) -> np.ndarray:
    omega = np.exp(logits - logits.max(axis=-1, keepdims=True))
    omega /= omega.sum(axis=-1, keepdims=True)
    return omega


def _blend(omega: np.ndarray, per_expert: np.ndarray) -> np.ndarray:
    """(B, K) weights of (B, K x out) expert outputs -> (B, out)."""
    return np.matmul(omega[:, None, :], per_expert.reshape(len(omega), omega.shape[1], -1))[:, 0]


class FoldedWeights:
    """A MANN's weights for one product per layer at inference (float32, folded in float64):

    - ``first`` (K x H + G, 137) and its bias: the experts' first layers stacked over the gating network's, with x's
      normalisation folded in (W ((x - m) / s) + b = (W / s) x + (b - (W / s) m)), so that both read the physical x;
    - ``gating``: the gating network's second and third layers;
    - ``hidden``, ``last`` (K x out, in) with the K biases stacked: the experts' other layers, y's normalisation
      folded into the last (its weights and biases times y's std, plus y's mean: the blend's weights sum to 1);
    - ``split``: where the experts' rows of ``first`` end (K x H).
    """

    def __init__(self, model: MANN) -> None:
        state = {k: v.detach().numpy().astype(np.float64) for k, v in model.state_dict().items()}
        (w1, b1), (w2, b2), (w3, b3) = ((state[f"layers.{i}.weight"], state[f"layers.{i}.bias"]) for i in range(3))
        self.experts, self.split = w1.shape[0], w1.shape[0] * w1.shape[1]
        scale = 1.0 / state["x_std"]
        first = np.concatenate([w1.reshape(self.split, -1), state["gating.1.weight"]]) * scale
        first_bias = np.concatenate([b1.ravel(), state["gating.1.bias"]]) - first @ state["x_mean"]
        y_std, y_mean = state["y_std"], state["y_mean"]
        f32 = lambda a: np.ascontiguousarray(a, dtype=np.float32)  # noqa: E731
        self.first = (f32(first), f32(first_bias))
        self.gating = [(f32(state[f"gating.{i}.weight"]), f32(state[f"gating.{i}.bias"])) for i in (4, 7)]
        self.hidden = (f32(w2.reshape(-1, w2.shape[2])), f32(b2.ravel()))
        self.last = (f32((w3 * y_std[:, None]).reshape(-1, w3.shape[2])), f32((b3 * y_std + y_mean).ravel()))


class NumpyMANN:
    """A MANN in numpy float32 (eval mode): ``predict(x (137,) physical) -> (y (103,) physical, omega (K,))``; four
    matrix-vector products a step (``FoldedWeights``), the K experts of a layer in one."""

    def __init__(self, model: MANN) -> None:
        self.weights = FoldedWeights(model)
        self.experts = self.weights.experts
        state = {k: v.detach().numpy().astype(np.float32) for k, v in model.state_dict().items()}
        self.x_mean, self.x_std, self.y_mean = (state[k] for k in ("x_mean", "x_std", "y_mean"))
        self.residual = residual_blocks(model.config.get("residual", "none"))
        self.start_joints, self.start_joint_velocities = state["start_joints"], state["start_joint_velocities"]

    def predict(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w, k = self.weights, self.experts
        x = np.asarray(x, dtype=np.float32)
        a = w.first[0] @ x + w.first[1]
        g = _elu(a[w.split :])
        g = _elu(w.gating[0][0] @ g + w.gating[0][1])
        omega = _softmax(w.gating[1][0] @ g + w.gating[1][1])
        h = _elu(omega @ a[: w.split].reshape(k, -1))
        h = _elu(omega @ (w.hidden[0] @ h + w.hidden[1]).reshape(k, -1))
        y = omega @ (w.last[0] @ h + w.last[1]).reshape(k, -1)
        for ys, xs in self.residual:
            y[ys] += x[xs] - self.y_mean[ys]  # the layers give the change in y's z-scores
        return y, omega

    def predict_batch(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``predict`` of B inputs at once: (B, 137) -> (B, 103), (B, K); one product per layer for all of them."""
        w = self.weights
        x = np.asarray(x, dtype=np.float32)
        a = (w.first[0] @ x.T).T + w.first[1]  # OpenBLAS: 2.6x x @ first.T
        g = _elu(a[:, w.split :])
        g = _elu(g @ w.gating[0][0].T + w.gating[0][1])
        omega = _softmax(g @ w.gating[1][0].T + w.gating[1][1])
        h = _elu(_blend(omega, a[:, : w.split]))
        h = _elu(_blend(omega, (w.hidden[0] @ h.T).T + w.hidden[1]))
        y = _blend(omega, (w.last[0] @ h.T).T + w.last[1])
        for ys, xs in self.residual:
            y[:, ys] += x[:, xs] - self.y_mean[ys]
        return y, omega


def _lean_graph(w: FoldedWeights):
    """``NumpyMANN.predict_batch`` as an ONNX graph (opset 17): physical x (batch, 137) -> y (batch, 103), omega
    (batch, K); the products named ``first``, ``gate2``, ``gate3``, ``hidden``, ``last``."""
    from onnx import TensorProto, helper, numpy_helper

    k = w.experts
    out = lambda name: len(getattr(w, name)[1]) // k  # noqa: E731
    constants = {
        "first_w": w.first[0].T, "first_b": w.first[1], "gate2_w": w.gating[0][0].T, "gate2_b": w.gating[0][1],
        "gate3_w": w.gating[1][0].T, "gate3_b": w.gating[1][1], "hidden_w": w.hidden[0].T, "hidden_b": w.hidden[1],
        "last_w": w.last[0].T, "last_b": w.last[1], "one": np.array([1], np.int64),
        "sizes": np.array([w.split, len(w.first[1]) - w.split], np.int64),
        "experts_of_first": np.array([-1, k, w.split // k], np.int64),
        "experts_of_hidden": np.array([-1, k, out("hidden")], np.int64),
        "experts_of_last": np.array([-1, k, out("last")], np.int64), "y_shape": np.array([-1, out("last")], np.int64),
    }  # fmt: skip
    node = helper.make_node
    nodes = [
        node("MatMul", ["x", "first_w"], ["a0"], name="first"),
        node("Add", ["a0", "first_b"], ["a1"]),
        node("Split", ["a1", "sizes"], ["experts1", "gate1"], axis=1),
        node("Elu", ["gate1"], ["g1"]),
        node("MatMul", ["g1", "gate2_w"], ["g2a"], name="gate2"),
        node("Add", ["g2a", "gate2_b"], ["g2b"]),
        node("Elu", ["g2b"], ["g2"]),
        node("MatMul", ["g2", "gate3_w"], ["g3a"], name="gate3"),
        node("Add", ["g3a", "gate3_b"], ["logits"]),
        node("Softmax", ["logits"], ["omega"], axis=1),
        node("Unsqueeze", ["omega", "one"], ["w"]),  # (B, 1, K)
        node("Reshape", ["experts1", "experts_of_first"], ["e1"]),
        node("MatMul", ["w", "e1"], ["h1a"]),
        node("Elu", ["h1a"], ["h1"]),
        node("MatMul", ["h1", "hidden_w"], ["h2a"], name="hidden"),
        node("Add", ["h2a", "hidden_b"], ["h2b"]),
        node("Reshape", ["h2b", "experts_of_hidden"], ["e2"]),
        node("MatMul", ["w", "e2"], ["h2c"]),
        node("Elu", ["h2c"], ["h2"]),
        node("MatMul", ["h2", "last_w"], ["h3a"], name="last"),
        node("Add", ["h3a", "last_b"], ["h3b"]),
        node("Reshape", ["h3b", "experts_of_last"], ["e3"]),
        node("MatMul", ["w", "e3"], ["h3"]),
        node("Reshape", ["h3", "y_shape"], ["y"]),
    ]
    value = lambda name, size: helper.make_tensor_value_info(name, TensorProto.FLOAT, ["batch", size])  # noqa: E731
    graph = helper.make_graph(
        nodes,
        "mann",
        [value("x", w.first[0].shape[1])],
        [value("y", out("last")), value("omega", k)],
        [numpy_helper.from_array(np.ascontiguousarray(v), name) for name, v in constants.items()],
    )
    return helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)], ir_version=9)


class OnnxMANN(NumpyMANN):
    """``NumpyMANN``'s step through ONNX Runtime (one thread, every graph optimisation), the compiled step of
    ``benchmarks/bench_generate.py``. ``weights``: ``float32`` (the same numbers as numpy, to float rounding) or
    ``int8``: the experts' three products and the first gating layer with int8 weights, one scale per output
    channel, and the activations quantised per call (ONNX Runtime's dynamic quantisation; the small gating layers
    stay float32): a quarter of the weight bytes (1.6 MB, within this CPU's 2 MB L2 where the float32 6.2 MB are
    not), at a cost in accuracy measured in benchmarks/README.md. Not for the residual variants (``residual`` must
    be ``none``)."""

    def __init__(self, model: MANN, weights: str = "float32") -> None:
        import tempfile

        import onnx
        import onnxruntime

        if weights not in ("float32", "int8"):
            raise UnknownNameError(f"weights must be float32 or int8, got {weights!r}")
        super().__init__(model)
        if self.residual:
            raise ConfigError("the ONNX Runtime step has no residual blocks; use NumpyMANN for a residual MANN")
        self.weights_type = weights
        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = options.inter_op_num_threads = 1
        options.graph_optimization_level = onnxruntime.GraphOptimizationLevel.ORT_ENABLE_ALL
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "mann.onnx"
            onnx.save(_lean_graph(self.weights), path)
            if weights == "int8":
                from onnxruntime.quantization import QuantType, quantize_dynamic

                quantize_dynamic(path, path, weight_type=QuantType.QInt8, per_channel=True,
                                 nodes_to_exclude=["gate2", "gate3"])  # fmt: skip
            self.session = onnxruntime.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])

    def predict(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        y, omega = self.session.run(None, {"x": np.asarray(x, dtype=np.float32)[None]})
        return y[0], omega[0]

    def predict_batch(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        y, omega = self.session.run(None, {"x": np.asarray(x, dtype=np.float32)})
        return y, omega


NETWORKS = ("numpy", "onnx", "onnx-int8")


def step_network(model: MANN, name: str = "numpy") -> NumpyMANN:
    """The generator's network step: ``numpy`` (float32, the reference), ``onnx`` (ONNX Runtime, the same numbers)
    or ``onnx-int8`` (ONNX Runtime with int8 weights: the fastest, not the same walk; benchmarks/README.md)."""
    if name not in NETWORKS:
        raise UnknownNameError(f"network must be one of {', '.join(NETWORKS)}, got {name!r}")
    return NumpyMANN(model) if name == "numpy" else OnnxMANN(model, "int8" if name == "onnx-int8" else "float32")


class _Physical(torch.nn.Module):
    """The exported graph: physical x (B, 137) -> physical y (B, 103), omega (B, K)."""

    def __init__(self, model: MANN) -> None:
        super().__init__()
        self.model = model

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.model.predict(x)


def export_onnx(model: MANN, path: Path) -> Path:
    """Write the model as ONNX (opset 17; input ``x`` (batch, 137) physical, outputs ``y`` and ``omega``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.onnx.export(
        _Physical(model.eval()),
        (torch.zeros(1, 137),),
        str(path),
        input_names=["x"],
        output_names=["y", "omega"],
        dynamic_axes={"x": {0: "batch"}, "y": {0: "batch"}, "omega": {0: "batch"}},
        opset_version=17,
        dynamo=False,
    )
    model.eval()  # the exporter can leave the module in training mode (dropout on)
    return path


def export_onnx_checked(model: MANN, path: Path, inputs: int = 16) -> tuple[Path, float]:
    """``export_onnx``, then ONNX Runtime against torch on ``inputs`` random inputs of the training data's spread:
    the file and the largest difference of any output."""
    import onnxruntime

    path = export_onnx(model, path)
    x = torch.randn(inputs, model.x_mean.numel()) * model.x_std + model.x_mean
    with torch.no_grad():
        expected = [t.numpy() for t in model.predict(x)]
    session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    got = session.run(None, {"x": x.numpy()})
    return path, max(float(np.abs(a - b).max()) for a, b in zip(got, expected))


class Rollout:
    """An autoregressive rollout: joints (S, 32) rad, the predicted base velocity (S, 2) m/s (forward, left in the
    previous ground-base frame) and yaw rate (S,) rad/s, and the blending coefficients (S, K)."""

    def __init__(self, joints: np.ndarray, base_velocity: np.ndarray, yaw_rate: np.ndarray, omega: np.ndarray) -> None:
        self.joints, self.base_velocity, self.yaw_rate, self.omega = joints, base_velocity, yaw_rate, omega


def rollout_along(model: NumpyMANN, x: np.ndarray, steps: int) -> Rollout:
    """``steps`` steps from the recorded input x[0]: each next input is the recorded x[s + 1] with its joint block
    replaced by the network's previous output (joints and joint velocities of the frame just generated)."""
    steps = min(steps, len(x))
    joints, velocity, yaw, omegas = [], [], [], []
    current = np.array(x[0], dtype=np.float32)
    for s in range(steps):
        y, omega = model.predict(current)
        joints.append(y[Y_SLICES["joints"]])
        velocity.append(y[Y_SLICES["base_velocity"]])
        yaw.append(float(y[Y_SLICES["yaw_rate"]][0]))
        omegas.append(omega)
        if s + 1 < steps:
            current = np.array(x[s + 1], dtype=np.float32)
            current[X_SLICES["joints"]] = y[Y_SLICES["joints"]]
            current[X_SLICES["joint_velocities"]] = y[Y_SLICES["joint_velocities"]]
    return Rollout(np.array(joints), np.array(velocity), np.array(yaw), np.array(omegas))
