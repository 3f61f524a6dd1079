#!/usr/bin/env bash
# The committed benchmark results: PPC on every suite, each reference policy on its own suite.
#   bash docs/results/run.sh            (about 25 minutes on two cores)
# then: coopenv report --update README.md docs/benchmark.md
set -euo pipefail
cd "$(dirname "$0")/../.."
out=docs/results
bench() { python -m coopenv benchmark --jobs 2 "$@"; }
for suite in reach sequence lift avoid either until mix patrol slalom narrow dwell paper; do
  bench --suite "$suite" --policy ppc --out "$out/${suite}_ppc.json"
done
bench --suite reach --policy zeros --out "$out/reach_zeros.json"
for pair in reach:ppo_reach sequence:ppo_sequence avoid:dagger_avoid either:ppo_either until:dagger_until \
            mix:dagger_mix; do
  suite=${pair%%:*} reference=${pair#*:}
  bench --suite "$suite" --policy "train/reference/$reference" --out "$out/${suite}_${reference}.json"
done
bench --suite team-reach --policy ppc --out "$out/team-reach_ppc.json"
bench --suite team-reach --policy follower=train/reference/rllib_followers --out "$out/team-reach_rllib_followers.json"
bench --suite team-reach --policy train/reference/rllib_team --out "$out/team-reach_rllib_team.json"
