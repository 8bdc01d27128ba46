#!/usr/bin/env bash
# The ablation of "kutta's improved controller" (docs/rl.md): each variant trains on kutta's
# fitted low-speed surrogate at the ablation budget (configs/ablation-surrogate-dpg.toml),
# seeds 0, 1, 2, one run at a time on one core (--executor inprocess).
#   benchmarks/ablation_improved.sh OUT VARIANT...    (variants below; OUT e.g. runs/ablation)
set -euo pipefail
out=$1
shift
settings() {
    case $1 in
        paper) ;;
        undershoot) echo "environment.reward.speed_undershoot=1.0" ;;
        heading) echo "environment.reward.heading_squared=1.5 environment.reward.heading_absolute=0.3" ;;
        previous-torque) echo 'environment.observations=["u","omega","theta_e","u_t","previous_torque"]' ;;
        target) echo "dpg.target_rate=0.05" ;;
        heading-curriculum)
            echo "heading_curriculum.kind=mixed heading_curriculum.starts=[0,50,100,150,250]"
            echo "heading_curriculum.max_steps=[0.0,0.2,0.5,1.0,1.6]"
            echo "heading_curriculum.max_rates=[0.0,0.01,0.03,0.06,0.1]" ;;
        undershoot-target) echo "environment.reward.speed_undershoot=1.0 dpg.target_rate=0.05" ;;
        improved)  # undershoot 2 and twice the paper's heading weights
            echo "CONFIG configs/quick-improved-surrogate-dpg.toml" ;;
        undershoot-2) echo "environment.reward.speed_undershoot=2.0" ;;
        all)  # every option: the improved config, the target networks, the previous torque
            echo "CONFIG configs/quick-improved-surrogate-dpg.toml dpg.target_rate=0.05"
            echo 'environment.observations=["u","omega","theta_e","u_t","previous_torque"]' ;;
        *) echo "unknown variant $1" >&2; exit 2 ;;
    esac
}
for variant in "$@"; do
    config=configs/ablation-surrogate-dpg.toml
    sets=()
    for word in $(settings "$variant"); do
        if [[ $word == CONFIG ]]; then config=next; continue; fi
        if [[ $config == next ]]; then config=$word; continue; fi
        sets+=(--set "$word")
    done
    for seed in 0 1 2; do
        run=$out/$variant-s$seed
        [[ -f $run/checkpoints/final/state.json ]] && continue
        rm -rf "$run"
        echo "$(date +%T) $variant seed $seed" >&2
        .venv/bin/kutta train surrogate-dpg --config "$config" --seed "$seed" "${sets[@]}" \
            --executor inprocess --out "$run" > /dev/null
    done
done
