# Shared by the lane scripts: `run OUT ARGS...` trains `ctoolc train ARGS
# --out OUT` unless OUT.log already says the run is done.
C=./target/release/ctoolc
run() {
  local out=$1; shift
  grep -q "^done:" "$out.log" 2>/dev/null && return
  rm -rf "$out"; mkdir -p "$(dirname "$out")"
  "$C" train "$@" --out "$out" > "$out.log" 2>&1
}
# `example_lane NAME`: the four runs of an example (docs/results.md): the
# shipped recipe's warm start (cloning lookahead, PPO, phase 2) and PPO from
# scratch with the README's two commands, training seeds $SEEDS (1), run
# folders under runs/NAME/.
example_lane() {
  local n=$1 R=examples/$1.ctool s
  for s in ${SEEDS:-1}; do
    run runs/$n/bc-s$s $R --config docs/results/configs/bc-lookahead.toml --seed $s
    run runs/$n/bc-hour-s$s $R --config examples/train/finetune-hour.toml --init runs/$n/bc-s$s --seed $s
    run runs/$n/p1-s$s $R --config examples/train/ppo.toml --seed $s
    run runs/$n/hour-s$s $R --config examples/train/finetune-hour.toml --init runs/$n/p1-s$s --seed $s
  done
}
