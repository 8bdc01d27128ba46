"""``kutta export``: a trained policy as ONNX, TorchScript or C99 source for a robot."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from kutta.cli.app import CheckpointArgument, app, print_json, reports_errors

_FORMAT_HELP = (
    "onnx (float32, onnxruntime), torchscript (.pt, torch.jit.load) or c (C99 source and "
    "header, no dependencies)."
)


@app.command("export", short_help="Export a trained policy as ONNX, TorchScript or C99 source.")
@reports_errors
def export(
    checkpoint: CheckpointArgument,
    format_name: Annotated[str, typer.Option("--format", help=_FORMAT_HELP)],
    out: Annotated[
        Path, typer.Option(help="File to write: .onnx, .pt or .c (the C header beside it, .h).")
    ],
) -> None:
    """Export a checkpoint's actor as observation -> torque (docs/robot.md).

    The observation is (u, omega, theta_e, u_t) in BL/s, rad/s, rad, BL/s; the output is
    the torque tau_m tanh(a / tau_m). Nothing is written if an argument is refused.
    """
    from kutta.errors import ParameterError
    from kutta.export import export_policy, output_paths
    from kutta.policy import Policy

    output_paths(format_name, out)  # refuse bad flags before loading anything
    if not checkpoint.is_dir():
        raise ParameterError(f"checkpoint {str(checkpoint)!r} is not a checkpoint directory")
    policy = Policy.load(checkpoint)
    written = export_policy(policy, format_name, out)
    print_json(
        {
            "checkpoint": str(checkpoint),
            "format": format_name,
            "files": [str(p) for p in written],
            "maps": "observation (u, omega, theta_e, u_t) -> torque",
            "torque_limit": policy.torque_limit,
            "dt": policy.dt,
        }
    )
