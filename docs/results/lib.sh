# Shared by the lane scripts: `run OUT ARGS...` trains `ctoolc train ARGS
# --out OUT` unless OUT.log already says the run is done.
C=./target/release/ctoolc
run() {
  local out=$1; shift
  grep -q "^done:" "$out.log" 2>/dev/null && return
  rm -rf "$out"; mkdir -p "$(dirname "$out")"
  "$C" train "$@" --out "$out" > "$out.log" 2>&1
}
