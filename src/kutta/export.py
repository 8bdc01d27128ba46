"""``kutta export``: a policy as a float32 ONNX model, a TorchScript file or C99 source.

Every export maps the policy's observation (n numbers in its recorded layout,
:attr:`kutta.Policy.observation_fields`: by default ``(u, omega, theta_e, u_t)`` [BL/s,
rad/s, rad, BL/s], n = 4) to the torque ``tau_m tanh(a / tau_m)`` (not the action in
[-1, 1]), in float32:

* ``onnx``: input ``observation`` (B, n) float32, output ``torque`` (B, 1) float32; the
  graph is written with ``onnx.helper`` (Gemm, Relu, Div, Tanh, Mul; opset 13), so no torch
  exporter is involved. The model's metadata ``kutta.policy`` holds the JSON of
  :meth:`kutta.Policy.metadata` (layout, units, ``tau_m``, ``dt``, training environment).
* ``torchscript``: a scripted module, ``torch.jit.load`` runs it without kutta; the same
  JSON is its extra file ``kutta.policy``.
* ``c``: ``NAME.c`` and ``NAME.h``, dependency-free C99: the weights as ``static const
  float`` arrays and ``int kutta_policy(const float obs[KUTTA_POLICY_INPUTS], float
  *torque)``, the header defining ``KUTTA_POLICY_INPUTS`` = n (0 on success; no
  allocation; ``tanhf`` is the one libm call).

The exported numbers agree with the float64 policy to about 1e-6 tau_m over the whole
observation box (``tests/unit/test_export.py`` holds them to 1e-4 tau_m).
"""

from __future__ import annotations

import io
import json
import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch

from kutta import checks
from kutta.agents.networks import MultiLayerPerceptron, layer_sizes, state_size
from kutta.errors import ParameterError
from kutta.fileio import write_bytes, write_text
from kutta.policy import METADATA_KEY, Policy

#: ``kutta export --format`` values and the suffix each output file must have.
EXPORT_FORMATS = {"onnx": ".onnx", "torchscript": ".pt", "c": ".c"}
#: ONNX operator set of the exported graph.
ONNX_OPSET = 13
#: ONNX IR version written (onnxruntime >= 1.10 reads it).
ONNX_IR_VERSION = 8
#: What each observation component is, for the C header's comment.
C_DESCRIPTIONS = {
    "u": "longitudinal speed [BL/s]",
    "omega": "yaw rate [rad/s]",
    "theta_e": "heading error wrap(theta_target - theta) [rad], in [-pi, pi]",
    "u_t": "target speed [BL/s]",
    "v": "sway speed of the centre of mass [BL/s]",
    "force_x": "fluid force along the body's x axis [mass BL/s^2]",
    "force_y": "fluid force along the body's y axis [mass BL/s^2]",
    "moment": "fluid moment about the centre of mass [mass BL^2/s^2]",
}


def _weights(policy: Policy) -> list[tuple[np.ndarray, np.ndarray]]:
    """(weight (out, in), bias (out,)) float32 per layer, from the policy's actor."""
    actor = policy.actor
    if actor is None:
        raise ParameterError(
            f"{policy.source} holds no weights to export: export from a checkpoint directory"
        )
    indices = sorted(int(key.split(".")[1]) for key in actor if key.endswith(".weight"))
    return [
        (
            np.asarray(actor[f"layers.{i}.weight"], dtype=np.float32),
            np.asarray(actor[f"layers.{i}.bias"], dtype=np.float32),
        )
        for i in indices
    ]


def output_paths(format_name: str, out: str | os.PathLike[str]) -> list[Path]:
    """The files an export writes (the C export adds the header ``NAME.h``), checked.

    Raises:
        ParameterError: unknown format, wrong suffix, a folder that does not exist, or an
            output that is a directory.
    """
    if format_name not in EXPORT_FORMATS:
        raise ParameterError(
            f"--format must be one of {', '.join(EXPORT_FORMATS)}, got {format_name!r}"
        )
    target = Path(out)
    suffix = EXPORT_FORMATS[format_name]
    if target.suffix != suffix:
        raise ParameterError(
            f"--out {str(target)!r}: a {format_name} export is a {suffix} file, "
            f"got suffix {target.suffix or '(none)'!r}"
        )
    paths = [target, target.with_suffix(".h")] if format_name == "c" else [target]
    folder = target.parent
    if not folder.is_dir():  # an export goes next to existing files: no folders are made
        raise ParameterError(f"--out {str(target)!r}: the folder {str(folder)!r} does not exist")
    return [checks.output_file("--out", path) for path in paths]


def export_policy(policy: Policy, format_name: str, out: str | os.PathLike[str]) -> list[Path]:
    """Write ``policy`` as ``format_name`` (:data:`EXPORT_FORMATS`) to ``out``; return the
    files written. Everything is checked before the first file is written."""
    paths = output_paths(format_name, out)
    layers = _weights(policy)
    if format_name == "onnx":
        write_bytes(paths[0], onnx_model(policy, layers))
    elif format_name == "torchscript":
        write_bytes(paths[0], torchscript_module(policy, layers))
    else:
        source, header = c_source(policy, layers, paths[1].name)
        write_text(paths[1], header)
        write_text(paths[0], source)
    return paths


def onnx_model(policy: Policy, layers: list[tuple[np.ndarray, np.ndarray]]) -> bytes:
    """The serialised float32 ONNX model: ``observation`` (B, n) -> ``torque`` (B, 1)."""
    try:
        import onnx
        from onnx import TensorProto, helper, numpy_helper
    except ImportError:
        raise ParameterError("an ONNX export needs onnx (pip install 'kutta[export]')") from None
    limit = np.array(policy.torque_limit, dtype=np.float32)
    initializers, nodes = [numpy_helper.from_array(limit, "torque_limit")], []
    current = "observation"
    for index, (weight, bias) in enumerate(layers):
        initializers += [
            numpy_helper.from_array(weight, f"layers.{2 * index}.weight"),
            numpy_helper.from_array(bias, f"layers.{2 * index}.bias"),
        ]
        linear = "raw" if index == len(layers) - 1 else f"linear{index}"
        nodes.append(
            helper.make_node(
                "Gemm",
                [current, f"layers.{2 * index}.weight", f"layers.{2 * index}.bias"],
                [linear],
                transB=1,
            )
        )
        if index < len(layers) - 1:
            nodes.append(helper.make_node("Relu", [linear], [f"hidden{index}"]))
            current = f"hidden{index}"
    nodes += [
        helper.make_node("Div", ["raw", "torque_limit"], ["scaled"]),
        helper.make_node("Tanh", ["scaled"], ["action"]),
        helper.make_node("Mul", ["action", "torque_limit"], ["torque"]),
    ]
    names = policy.observation_fields
    graph = helper.make_graph(
        nodes,
        "kutta_policy",
        [helper.make_tensor_value_info("observation", TensorProto.FLOAT, ["batch", len(names)])],
        [helper.make_tensor_value_info("torque", TensorProto.FLOAT, ["batch", 1])],
        initializers,
    )
    model = helper.make_model(
        graph,
        producer_name="kutta",
        opset_imports=[helper.make_opsetid("", ONNX_OPSET)],
        doc_string=f"kutta policy: observation ({', '.join(names)}) -> torque",
    )
    model.ir_version = ONNX_IR_VERSION
    helper.set_model_props(model, {METADATA_KEY: json.dumps(policy.metadata())})
    onnx.checker.check_model(model)
    return bytes(model.SerializeToString())


def torchscript_module(policy: Policy, layers: list[tuple[np.ndarray, np.ndarray]]) -> bytes:
    """The serialised TorchScript module: (B, n) float32 observations -> (B, 1) torques."""
    network = MultiLayerPerceptron(layer_sizes(state_size(policy.observation_fields)))
    linear = [m for m in network.layers if isinstance(m, torch.nn.Linear)]
    with torch.no_grad():
        for dense, (weight, bias) in zip(linear, layers, strict=True):
            dense.weight.copy_(torch.from_numpy(weight.astype(np.float64)))
            dense.bias.copy_(torch.from_numpy(bias.astype(np.float64)))
    module = TorqueModule(network.layers.float(), policy.torque_limit)
    module.eval()
    buffer = io.BytesIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # torch.jit's deprecation notice
        scripted = torch.jit.script(module)
        torch.jit.save(scripted, buffer, _extra_files={METADATA_KEY: json.dumps(policy.metadata())})
    return buffer.getvalue()


class TorqueModule(torch.nn.Module):
    """observation (B, n) float32 -> torque ``tau_m tanh(a / tau_m)`` (B, 1) float32."""

    def __init__(self, layers: torch.nn.Module, torque_limit: float) -> None:
        super().__init__()
        self.layers = layers
        self.torque_limit = float(torque_limit)

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        """(B, n) float32 -> (B, 1) float32 torques."""
        raw = self.layers(observation)
        return self.torque_limit * torch.tanh(raw / self.torque_limit)


def _c_float(value: float | np.floating[Any]) -> str:
    """A C float literal that parses to exactly the float32 ``value``."""
    text = np.format_float_scientific(np.float32(value), unique=True, exp_digits=2)
    return f"{text}f"


def _c_array(name: str, values: np.ndarray, per_line: int = 6) -> str:
    flat = [_c_float(v) for v in np.asarray(values, dtype=np.float32).ravel()]
    rows = [", ".join(flat[i : i + per_line]) for i in range(0, len(flat), per_line)]
    body = ",\n    ".join(rows)
    return f"static const float {name}[{len(flat)}] = {{\n    {body}\n}};\n"


def c_source(
    policy: Policy, layers: list[tuple[np.ndarray, np.ndarray]], header_name: str
) -> tuple[str, str]:
    """``(source, header)``: dependency-free C99 of the policy (observation -> torque)."""
    meta = policy.metadata()
    environment = meta["environment"]
    trained = (
        "an unrecorded environment (the paper's defaults)"
        if environment is None
        else f"the {environment['backend']} with {json.dumps(environment['params'])}"
    )
    if environment is not None and environment.get("wrappers"):
        trained += f",\n * disturbed by {json.dumps(environment['wrappers'])}"
    names = policy.observation_fields
    inputs = "\n".join(
        f" * obs[{index}] = {name:<8} {C_DESCRIPTIONS[name]}" for index, name in enumerate(names)
    )
    guard = "KUTTA_POLICY_H"
    width = max(w.shape[0] for w, _ in layers)
    header = f"""\
/* kutta policy: observation -> torque, generated by `kutta export --format c`.
 *
 * Source: {policy.source}
 * Trained on {trained}.
 *
{inputs}
 *
 * *torque = tau_m * tanh(a / tau_m), a the network's raw output; |*torque| <= tau_m.
 * Hold it for KUTTA_POLICY_DT seconds (the control interval of the training).
 * Returns 0 on success, -1 if obs or torque is NULL, -2 if an observation is not finite
 * (then *torque = 0). No allocation, no global state: safe to call from an interrupt.
 */
#ifndef {guard}
#define {guard}

#define KUTTA_POLICY_INPUTS {len(names)}
#define KUTTA_POLICY_OBSERVATION_SIZE KUTTA_POLICY_INPUTS /* its earlier name */
#define KUTTA_POLICY_TORQUE_LIMIT {_c_float(policy.torque_limit)}
#define KUTTA_POLICY_DT {_c_float(policy.dt)}

#ifdef __cplusplus
extern "C" {{
#endif

int kutta_policy(const float obs[KUTTA_POLICY_INPUTS], float *torque);

#ifdef __cplusplus
}}
#endif

#endif /* {guard} */
"""
    arrays = []
    for index, (weight, bias) in enumerate(layers):
        arrays.append(_c_array(f"kutta_w{index}", weight))
        arrays.append(_c_array(f"kutta_b{index}", bias))
    sizes = [layers[0][0].shape[1], *(w.shape[0] for w, _ in layers)]
    calls = []
    buffers = ["kutta_a", "kutta_b"]
    current = "obs"
    for index in range(len(layers)):
        target = buffers[index % 2]
        relu = 0 if index == len(layers) - 1 else 1
        calls.append(
            f"    kutta_dense(kutta_w{index}, kutta_b{index}, {sizes[index]}, "
            f"{sizes[index + 1]}, {current}, {target}, {relu});"
        )
        current = target
    source = f"""\
/* kutta policy: observation -> torque (see {header_name}). Generated; do not edit. */
#include "{header_name}"

#include <math.h>

{"".join(arrays)}
/* y = W x + b (W row-major, n_out x n_in), then ReLU if relu. */
static void kutta_dense(const float *w, const float *b, int n_in, int n_out,
                        const float *x, float *y, int relu)
{{
    int o, k;
    for (o = 0; o < n_out; ++o) {{
        float total = b[o];
        for (k = 0; k < n_in; ++k) {{
            total += w[o * n_in + k] * x[k];
        }}
        y[o] = (relu && total < 0.0f) ? 0.0f : total;
    }}
}}

int kutta_policy(const float obs[KUTTA_POLICY_INPUTS], float *torque)
{{
    float kutta_a[{width}];
    float kutta_b[{width}];
    float value;
    int k;
    if (obs == 0 || torque == 0) {{
        return -1;
    }}
    for (k = 0; k < KUTTA_POLICY_INPUTS; ++k) {{
        if (!isfinite(obs[k])) {{
            *torque = 0.0f;
            return -2;
        }}
    }}
{chr(10).join(calls)}
    value = KUTTA_POLICY_TORQUE_LIMIT * tanhf({current}[0] / KUTTA_POLICY_TORQUE_LIMIT);
    if (value > KUTTA_POLICY_TORQUE_LIMIT) {{
        value = KUTTA_POLICY_TORQUE_LIMIT;
    }} else if (value < -KUTTA_POLICY_TORQUE_LIMIT) {{
        value = -KUTTA_POLICY_TORQUE_LIMIT;
    }}
    *torque = value;
    return 0;
}}
"""
    return source, header
