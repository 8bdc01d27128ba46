"""Train an SB3 baseline at a budget, fine-tune it on the swimmer, evaluate both: the numbers.

For one algorithm and seed: :func:`kutta.baselines.training.train_sb3` on the surrogate
(``--params``: the fitted low-speed surrogate shipped in ``configs/surrogates`` by default),
then (unless ``--swimmer-steps 0``) :func:`~kutta.baselines.training.fine_tune_sb3` on the
swimmer; each policy is evaluated deterministically from rest on the surrogate and on the
swimmer at u_t = 0.8, 1.5, 2.5 (constant heading, 100 s episodes; reward per step of eq. (13)
over the whole episode and after the 50 s transient) with
:func:`kutta.experiments.evaluation.evaluate_policy`. Prints one JSON document.

Run: ``.venv/bin/python benchmarks/study_baselines.py --algorithm td3 --out runs/study-td3``
(``--budget quick|full`` or explicit ``--steps``, ``--n-envs``, ``--gradient-steps``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from kutta.agents.config import EVALUATION_SEED, EVALUATION_TARGETS, EnvironmentConfig
from kutta.baselines.config import baseline_budget
from kutta.baselines.training import BaselineRun, fine_tune_sb3, train_sb3
from kutta.envs.spec import EnvironmentSpec
from kutta.experiments.evaluation import evaluate_policy

ROOT = Path(__file__).resolve().parents[1]
FITTED = ROOT / "configs" / "surrogates" / "kutta-low-speed.toml"


def _metrics_of_any_policy(run: BaselineRun, backend: str, sleigh_params: str) -> list[Any]:
    """What evaluate_policy reports, for a policy of other network sizes (no kutta actor):
    the same episodes from rest, with the mean u over the last 50 s."""
    if backend == "sleigh":
        spec = EnvironmentSpec.sleigh(sleigh_params)
    else:
        spec = EnvironmentSpec.swimmer()
    metrics = []
    for target in EVALUATION_TARGETS:
        env = spec.make_vector_env(1)
        observation, _ = env.reset(seed=EVALUATION_SEED, options={"u_target": target})
        rewards, speeds = [], []
        for _ in range(spec.steps):
            observation, reward, _, _, _ = env.step(run.policy(observation))
            rewards.append(float(reward[0]))
            speeds.append(float(observation[0, 0]))
        half = len(rewards) // 2
        metrics.append(
            {
                "u_target": target,
                "reward_per_step": float(np.mean(rewards)),
                "reward_per_step_after_transient": float(np.mean(rewards[half:])),
                "mean_u": float(np.mean(speeds[half:])),
            }
        )
    return metrics


def evaluate(run: BaselineRun, sleigh_params: str) -> dict[str, Any]:
    """Reward per step (whole episode, after 50 s) at each target on both backends."""
    result: dict[str, Any] = {}
    for backend in ("sleigh", "swimmer"):
        started = time.perf_counter()
        if run.policy.actor is None:
            metrics = _metrics_of_any_policy(run, backend, sleigh_params)
        else:
            metrics = evaluate_policy(
                run.checkpoint,
                backend,
                list(EVALUATION_TARGETS),
                sleigh_params if backend == "sleigh" else None,
            ).metrics
        result[backend] = {
            f"{m['u_target']:g}": {
                "reward_per_step": round(float(m["reward_per_step"] or 0.0), 4),
                "after_transient": round(float(m["reward_per_step_after_transient"] or 0.0), 4),
                "mean_u": round(float(m["mean_u"] or 0.0), 3),
            }
            for m in metrics
        }
        result[backend]["seconds"] = round(time.perf_counter() - started, 1)
    return result


def summary(run: BaselineRun) -> dict[str, Any]:
    """Budget and wall time of a run."""
    return {
        "env_steps": run.env_steps,
        "gradient_steps": run.gradient_steps,
        "n_envs": run.config.n_envs,
        "wall_seconds": round(run.wall_seconds, 1),
        "steps_per_second": round(run.env_steps / run.wall_seconds, 1),
        "final_reward_per_step": run.final_reward_per_step,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algorithm", default="td3")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--budget", default="quick")
    parser.add_argument("--steps", type=int, default=None)
    parser.add_argument("--n-envs", type=int, default=None)
    parser.add_argument("--gradient-steps", type=int, default=None)
    parser.add_argument("--swimmer-steps", type=int, default=None)
    parser.add_argument("--params", default=str(FITTED))
    parser.add_argument("--net-arch", default="", help="comma-separated widths")
    parser.add_argument("--action-noise", type=float, default=None, help="TD3 only")
    args = parser.parse_args()
    budget = baseline_budget(args.budget)
    changes = budget.surrogate_changes()
    for key, value in (
        ("env_steps", args.steps),
        ("n_envs", args.n_envs),
        ("gradient_steps", args.gradient_steps),
    ):
        if value is not None:
            changes[key] = value
    if args.action_noise is not None:
        changes["action_noise"] = args.action_noise
    if args.net_arch:
        changes["net_arch"] = tuple(int(w) for w in args.net_arch.split(","))
    environment = EnvironmentConfig(sleigh_params=args.params)
    surrogate = train_sb3(
        args.algorithm,
        environment,
        seed=args.seed,
        out=args.out / "surrogate",
        progress_bar=False,
        **changes,
    )
    result: dict[str, Any] = {
        "algorithm": args.algorithm,
        "seed": args.seed,
        "surrogate": {**summary(surrogate), "evaluation": evaluate(surrogate, args.params)},
    }
    print(json.dumps(result, indent=1), flush=True)
    swimmer_changes = budget.swimmer_changes()
    if args.swimmer_steps is not None:
        swimmer_changes["env_steps"] = args.swimmer_steps
    if swimmer_changes["env_steps"] > 0:
        steps = swimmer_changes.pop("env_steps")
        tuned = fine_tune_sb3(
            surrogate.checkpoint,
            steps,
            out=args.out / "fine-tuned",
            progress_bar=False,
            **swimmer_changes,
        )
        result["fine_tuned"] = {**summary(tuned), "evaluation": evaluate(tuned, args.params)}
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
