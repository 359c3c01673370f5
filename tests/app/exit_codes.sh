#!/usr/bin/env bash
# The exit codes of `insmc run` (app/commands.hpp): 0 clean, 1 a run that cannot give statistics,
# 2 a scenario file error with FILE:LINE, 4 complete results with warnings on stderr; and of
# `insmc export` (0, 1, 2).
# Usage: tests/app/exit_codes.sh BUILD_DIR
set -u
insmc="$1/insmc"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail=0
expect() {  # expect CODE PATTERN FILE: exit code and a line of stderr
  local code=$1 pattern=$2 file=$3
  "$insmc" run "$file" --out "$dir/out_$(basename "$file" .yaml)" >/dev/null 2>"$dir/err"
  local got=$?
  if [ "$got" -ne "$code" ] || ! grep -q -- "$pattern" "$dir/err"; then
    echo "FAIL: $(basename "$file"): exit $got (expected $code), stderr:"; cat "$dir/err"; fail=1
  else
    echo "ok: $(basename "$file") exit $got"
  fi
}
cat > "$dir/clean.yaml" <<'Y'
name: clean
alignment_s: 20
segments:
  - accelerate: {speed_mps: 10, accel_mps2: 1}
  - cruise: {duration_s: 20}
trials: 2
filter: {estimators: [ekf15_full]}
Y
cat > "$dir/never.yaml" <<'Y'
name: never
alignment_s: 20
segments:
  - wait: {duration_s: 30}
trials: 2
filter: {estimators: [ekf15_full]}
Y
cat > "$dir/bad.yaml" <<'Y'
name: bad
alignment_s: 20
segments:
  - cruise: {duration_s: -3}
Y
cat > "$dir/barely.yaml" <<'Y'
name: barely
alignment_s: 20
segments:
  - accelerate: {speed_mps: 1.85, accel_mps2: 1}
  - cruise: {duration_s: 8}
  - brake: {accel_mps2: 1}
  - wait: {duration_s: 5}
trials: 20
seed: 1
filter: {estimators: [ekf15_full]}
Y
expect 0 "trials" "$dir/clean.yaml"
expect 1 "never started in any of the 2 trials" "$dir/never.yaml"
expect 2 "bad.yaml:4: key 'segments\[0\].cruise.duration_s'" "$dir/bad.yaml"
expect 4 "warning \[trials_not_started\]" "$dir/barely.yaml"
# insmc export: 0 written, 2 a scenario file error, 1 an estimator the replay cannot run.
expect_export() {  # expect_export CODE PATTERN ARGS...: exit code and a line of its output
  local code=$1 pattern=$2; shift 2
  "$insmc" export "$@" >"$dir/out" 2>"$dir/err"
  local got=$?
  if [ "$got" -ne "$code" ] || ! cat "$dir/out" "$dir/err" | grep -q -- "$pattern"; then
    echo "FAIL: export $*: exit $got (expected $code), stderr:"; cat "$dir/err"; fail=1
  else
    echo "ok: export $(basename "$1") exit $got"
  fi
}
expect_export 0 "IMU lines" "$dir/clean.yaml" --trial 0 --out "$dir/export_clean"
expect_export 2 "bad.yaml:4: key 'segments\[0\].cruise.duration_s'" "$dir/bad.yaml" --trial 0 --out "$dir/export_bad"
cat > "$dir/ins_only.yaml" <<'Y'
name: ins_only
alignment_s: 20
segments:
  - accelerate: {speed_mps: 10, accel_mps2: 1}
  - cruise: {duration_s: 20}
filter: {estimators: [ins_only, gps_only]}
Y
expect_export 1 "none of the scenario's estimators can be replayed" "$dir/ins_only.yaml" --trial 0 --out "$dir/export_ins"
expect_export 1 "never started" "$dir/never.yaml" --trial 0 --out "$dir/export_never"
exit $fail
