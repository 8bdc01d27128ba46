"""The names and places of the reproduction's training runs, spelled once.

A run's name is its family and its seed, ``<family>-s<seed>``:

- ``low-pretrain``, ``low-random``, ``high-pretrain``: DPG on the low- or high-speed
  surrogate, the actor pre-trained or random (stage ``surrogate``);
- ``transfer-low``, ``transfer-high``: fine-tuning on the swimmer from a surrogate's
  policy; ``direct``: DPG directly on the swimmer (stage ``swimmer``);
- ``low-surrogate``, ``high-surrogate``: a surrogate policy evaluated on the swimmer
  (stage ``fig678``);
- ``improved-low``, ``improved-transfer-low``: kutta's improved controller on the
  low-speed surrogate and fine-tuned on the swimmer (stage ``improved``).
"""

from __future__ import annotations

from pathlib import Path

#: The stage directories that hold training runs and the fitted surrogates.
SURROGATE_STAGE, SWIMMER_STAGE, FITS_STAGE = "surrogate", "swimmer", "fig3"
#: The surrogate fits, by the speed of the swimmer data they come from.
FITS = ("low", "high")
#: The family of the direct-RL baseline on the swimmer.
DIRECT = "direct"
#: The ``improved`` stage's directory and its run families (kutta's improved controller):
#: DPG on the low-speed surrogate, then fine-tuning on the swimmer.
IMPROVED_STAGE = "improved"
IMPROVED_SURROGATE, IMPROVED_TRANSFER = "improved-low", "improved-transfer-low"


def surrogate_family(fit: str, init: str) -> str:
    """``low-pretrain``: DPG on surrogate ``fit`` with actor initialisation ``init``."""
    return f"{fit}-{init}"


def transfer_family(fit: str) -> str:
    """``transfer-low``: fine-tuning on the swimmer from surrogate ``fit``'s policy."""
    return f"transfer-{fit}"


def surrogate_policy_family(fit: str) -> str:
    """``low-surrogate``: surrogate ``fit``'s pre-trained DPG policy, on the swimmer."""
    return f"{fit}-surrogate"


def run_name(family: str, seed: int | str) -> str:
    """``<family>-s<seed>`` (``seed = "*"`` gives the glob of every seed)."""
    return f"{family}-s{seed}"


def family_of(name: str) -> str:
    """The family of a run name: ``family_of("transfer-low-s0") == "transfer-low"``."""
    return name.rsplit("-s", 1)[0]


def fit_file(out: Path, fit: str) -> Path:
    """``OUT/fig3/<fit>-speed.toml``: the fitted surrogate's parameters."""
    return out / FITS_STAGE / f"{fit}-speed.toml"


def best_checkpoint(run_dir: Path) -> Path:
    """The best actor (and critic) of a training run."""
    return run_dir / "checkpoints" / "best"
