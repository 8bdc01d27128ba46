"""Speed of one policy inference (batch 1) on one core: ONNX, TorchScript, torch, numpy.

Prints the median time of one call of observation -> torque, batch 1, over many calls:

* ONNX (``kutta export --format onnx``, onnxruntime, one thread) -- the bar: <= 50 us;
* TorchScript (``kutta export --format torchscript``, one thread);
* the float64 torch ``Actor`` module (what training uses);
* ``kutta.Policy.torque`` on a checkpoint (numba's float64 row kernel, with the checks
  of the observation) and the bare ``numpy_forward`` kernel.

Run: ``.venv/bin/python benchmarks/bench_policy.py [--checkpoint DIR] [--calls 20000]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe
from kutta.agents.networks import Actor, flatten, numpy_forward
from kutta.export import export_policy
from kutta.policy import Policy

ROOT = Path(__file__).resolve().parents[1]


def median_call(function: Callable[[], object], calls: int, repeats: int = 5) -> float:
    """Median over ``repeats`` of the mean time of one call [s]."""
    for _ in range(min(calls, 1000)):
        function()  # warm up (compilation, allocator)
    means = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            function()
        means.append((time.perf_counter() - start) / calls)
    return statistics.median(means)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", type=Path, default=ROOT / "policies" / "quick-low-speed")
    parser.add_argument("--calls", type=int, default=20_000)
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(describe())
    policy = Policy.load(args.checkpoint)
    observation = np.array([[1.0, 0.1, 0.2, 1.0]], dtype=np.float32)
    rows = observation.astype(np.float64)
    results: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as scratch:
        try:
            import onnxruntime

            (onnx_file,) = export_policy(policy, "onnx", Path(scratch) / "policy.onnx")
            options = onnxruntime.SessionOptions()
            options.intra_op_num_threads = options.inter_op_num_threads = 1
            session = onnxruntime.InferenceSession(
                str(onnx_file), options, providers=["CPUExecutionProvider"]
            )
            feed = {"observation": observation}
            results["onnx (onnxruntime, batch 1)"] = median_call(
                lambda: session.run(None, feed), args.calls
            )
        except ImportError:
            print("onnxruntime is not installed (pip install 'kutta[export]'): ONNX skipped")
        (script_file,) = export_policy(policy, "torchscript", Path(scratch) / "policy.pt")
        script = torch.jit.load(str(script_file))
        tensor = torch.from_numpy(observation)
        with torch.no_grad():
            results["torchscript (float32)"] = median_call(lambda: script(tensor), args.calls)
            actor = Actor()
            actor.load_numpy_state(policy.actor or {})
            inputs = torch.from_numpy(rows)
            results["torch Actor (float64)"] = median_call(lambda: actor(inputs), args.calls)
    results["kutta.Policy.torque (float64)"] = median_call(
        lambda: policy.torque(rows[0]), args.calls
    )
    layers = flatten(policy.actor or {})
    results["numpy_forward kernel (float64)"] = median_call(
        lambda: numpy_forward(layers, rows), args.calls
    )
    print(f"policy: {args.checkpoint}")
    for name, seconds in results.items():
        print(f"{name:34s} {1e6 * seconds:8.1f} us per inference")
    onnx_time = results.get("onnx (onnxruntime, batch 1)")
    if onnx_time is not None:
        verdict = "meets" if onnx_time <= 50e-6 else "misses"
        print(f"ONNX bar (<= 50 us): {verdict} ({1e6 * onnx_time:.1f} us)")


if __name__ == "__main__":
    main()
