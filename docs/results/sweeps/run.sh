#!/usr/bin/env bash
# The robustness sweeps of docs/robustness.md: PPC, the committed references and the domain-randomised
# leader on held-out seeds (coopenv sweep): PPC at five levels of each perturbation, 20 episodes a level;
# the learned leaders at three of them (20 episodes a level, the references 10); not in the default:
# ``team`` PPC and the learned followers (the domain-randomised ones beside) on team-reach, ``teams``
# the RLlib references that learn the leader there, ``leaders`` the other families' references beside
# PPC on their suites (5 episodes a level). Run from the repository root:
# [JOBS=N] [RESUME=1] bash docs/results/sweeps/run.sh [POLICY...]   (default: every policy below; ~2 h on 2 cores)
set -euo pipefail
out=docs/results/sweeps
jobs=${JOBS:-2}
sweep() {  # suite policy name episodes perturbation levels [--set KEY=VALUE]
  local suite=$1 policy=$2 name=$3 episodes=$4 perturbation=$5 levels=$6; shift 6
  local file="$out/${suite}_${name}_${perturbation}.json"
  if [[ -n ${RESUME:-} && -f $file ]]; then return; fi  # RESUME=1: keep the sweeps already written
  python -m coopenv sweep --suite "$suite" --policy "$policy" --perturb "$perturbation" --levels "$levels" "$@" \
    --episodes "$episodes" --jobs "$jobs" --out "$file"
}
grid() {  # suite policy name episodes: every perturbation at its five levels
  sweep "$@" slab_force 4,8,12,16,24
  sweep "$@" slab_torque 4,8,16,32,64
  sweep "$@" obs_noise 0.008,0.016,0.032,0.064,0.128
  sweep "$@" obs_delay 2,4,8,12,16
  sweep "$@" action_delay 4,8,12,16,24
  sweep "$@" mass_range 0.1,0.15,0.2,0.25,0.29
  sweep "$@" com_offset 0.05,0.1,0.15,0.2,0.24 --set mass_range=0.25:0.25
  sweep "$@" base_friction 0.005,0.01,0.015,0.02,0.03
}
short() {  # suite policy name episodes: every perturbation at three of its levels (the learned leaders)
  sweep "$@" slab_force 4,8,12
  sweep "$@" slab_torque 4,8,16
  sweep "$@" obs_noise 0.016,0.064,0.128
  sweep "$@" obs_delay 2,4,8
  sweep "$@" action_delay 4,8,16
  sweep "$@" mass_range 0.1,0.2,0.29
  sweep "$@" com_offset 0.1,0.2,0.24 --set mass_range=0.25:0.25
  sweep "$@" base_friction 0.005,0.01,0.015
}
policies=${*:-"ppc dr dr2 ppo"}
for p in $policies; do
  case $p in
    ppc) grid reach ppc ppc 20; grid sequence ppc ppc 20 ;;
    dr) short reach train/reference/dagger_reach_dr dagger_reach_dr 20 ;;
    dr2) short reach train/reference/dagger_reach_dr2 dagger_reach_dr2 20 ;;
    team) for policy in ppc follower=train/reference/rllib_followers follower=train/reference/rllib_followers_dr; do
            name=${policy##*/}; name=${name#follower=}
            short team-reach "$policy" "$name" 10
          done ;;
    teams) for run in rllib_leader rllib_team rllib_team_cloned rllib_team_wrench; do
             short team-reach train/reference/$run $run 5
           done ;;
    leaders) for pair in avoid:dagger_avoid until:dagger_until either:ppo_either mix:dagger_mix; do
               suite=${pair%%:*} run=${pair#*:}
               short "$suite" ppc ppc 5
               short "$suite" train/reference/$run $run 5
             done ;;
    ppo) short reach train/reference/ppo_reach ppo_reach 10; short sequence train/reference/ppo_sequence ppo_sequence 10 ;;
  esac
done
