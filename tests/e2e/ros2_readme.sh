#!/usr/bin/env bash
# Real ROS 2, on rmw_cyclonedds_cpp and rmw_fastrtps_cpp: the README's ROS 2 block
# (between the `ros2-commands: begin/end` markers of README.md) executed verbatim, line by
# line, in one shell as a user would type it, in a scratch copy of the repository root
# (symlinks: msg, launch-scripts, config, tests; colcon's build/install/log stay out of the
# tree). Each line must exit 0 with no unexpected stderr (lib/ros2-warnings.allow) and no
# "failed"/"error" in its output; a line ending in `&` runs in the background (SIGINT at
# the end, must exit cleanly); `ros2 topic hz` is stopped after 5 s as Ctrl-C would.
# Then the loop must have converged to the block's last setpoint. Also: every `ros2 ...`
# command line shown in README.md, crates/node/README.md and tests/rclpy/README.md is a
# line of the block (so documentation and test cannot drift). ≈ 50 s per RMW.
. "$(dirname "$0")/lib/ros2.sh"
block=$LOGDIR/block.sh
awk '/<!-- ros2-commands: begin/ {on=1; next} /<!-- ros2-commands: end/ {on=0} on && !/^```/' "$ROOT/README.md" >"$block"
[ -s "$block" ]; check readme_block_found $? "$(wc -l <"$block") lines"
[ -s "$block" ] || finish
strip() { sed -E 's/[[:space:]]+#[^"]*$//; s/[[:space:]]+$//; s/^[[:space:]]+//'; }
# every ros2 command line in the READMEs' code is a line of the block
missing=$(for f in README.md crates/node/README.md tests/rclpy/README.md; do
  awk '/^```/ {code = !code; next} code || /^    / {print}' "$ROOT/$f" | strip | grep -E '^ros2 ' | while IFS= read -r l; do
    strip <"$block" | grep -qxF -- "$l" || echo "$f: $l"; done; done || true)
[ -z "$missing" ]; check readme_ros2_lines_all_tested $? "$(echo "$missing" | head -3 | tr '\n' ';')"

# the block's last combined setpoint: where the loop must end up
read -r SP_X SP_Y SP_F < <(grep 'hybrid_smc_msgs/msg/HybridSetpoint' "$block" | tail -1 \
  | sed -E 's/.*x: *([-0-9.]+), *y: *([-0-9.]+)\}, *force: *([-0-9.]+).*/\1 \2 \3/')
[ -n "${SP_F:-}" ]; check readme_block_last_setpoint $? "force ${SP_F:-?} N at (${SP_X:-?}, ${SP_Y:-?})"
work=$LOGDIR/work
mkdir -p "$work"
for d in msg launch-scripts config tests; do ln -s "$ROOT/$d" "$work/$d"; done
readme_block() {
  local i=0 line gen=$RLOG/run-block.sh
  {
    echo 'cd "$1"; RLOG=$2; BG=()'
    while IFS= read -r line; do
      i=$((i + 1))
      line=$(printf '%s\n' "$line" | strip)   # the trailing comment only
      if [[ "$line" == *[!\&]'&' ]]; then
        # a background line: its output to files, its pid kept
        echo "{ ${line%&} ; } >\"\$RLOG/readme_$i.out\" 2>\"\$RLOG/readme_$i.err\" & BG+=(\$!); echo 0 >\"\$RLOG/readme_$i.rc\""
      elif [[ "$line" == 'ros2 topic hz'* ]]; then
        echo "timeout -s INT 5 $line >\"\$RLOG/readme_$i.out\" 2>\"\$RLOG/readme_$i.err\"; r=\$?; [ \$r = 124 ] && r=0; echo \$r >\"\$RLOG/readme_$i.rc\""
      else
        echo "{ $line
} >\"\$RLOG/readme_$i.out\" 2>\"\$RLOG/readme_$i.err\"; echo \$? >\"\$RLOG/readme_$i.rc\""
      fi
      printf '%s\n' "$line" >"$RLOG/readme_$i.cmd"
    done <"$block"
    echo 'for p in "${BG[@]}"; do echo "$p" >>"$RLOG/bg.pids"; done'
    echo 'sleep 2; . install/setup.bash 2>/dev/null; ros2 topic echo --once /hybrid_smc/state >"$RLOG/state.out" 2>/dev/null'
    echo 'for _ in $(seq 40); do python3 - "$RLOG/state.out" <<'"'PY'"' && break'
    echo 'import sys, yaml; s = [d for d in yaml.safe_load_all(open(sys.argv[1])) if d][-1]'
    echo "f, x, y = $SP_F, $SP_X, $SP_Y"
    echo 'ok = abs(s["force"] - f) <= max(0.05 * f, 0.5) and s["force_setpoint"] == f and abs(s["tool_position"]["x"] - x) < 0.005 and abs(s["tool_position"]["y"] - y) < 0.005'
    echo 'sys.exit(0 if ok else 1)'
    echo 'PY'
    echo '  sleep 0.3; ros2 topic echo --once /hybrid_smc/state >"$RLOG/state.out" 2>/dev/null; done'
    echo 'cp "$RLOG/state.out" "$RLOG/final_state.out"'
    echo 'for p in "${BG[@]}"; do kill -INT "$p"; done'
    echo 'for p in "${BG[@]}"; do wait "$p"; echo $? >>"$RLOG/bg.rc"; done'
  } >"$gen"
  : >"$RLOG/bg.rc"
  local t0; t0=$(now)
  timeout --kill-after=10 150 bash "$gen" "$work" "$RLOG" >"$RLOG/block.out" 2>&1
  CHECK_SECS=$(since "$t0"); check readme_block_ran $? "$(tail -c 200 "$RLOG/block.out" | tr '\n' ' ')"
  local n rc bad
  for n in $(seq "$i"); do
    rc=$(cat "$RLOG/readme_$n.rc" 2>/dev/null || echo missing)
    bad=$(unexpected_stderr "$RLOG/readme_$n.err" 2>/dev/null)
    if [ "$rc" != 0 ]; then check "readme_line_$n" 1 "exit $rc: $(cat "$RLOG/readme_$n.cmd") :: $(tail -c 200 "$RLOG/readme_$n.err" | tr '\n' ' ')"
    elif [ -n "$bad" ]; then check "readme_line_$n" 1 "$(cat "$RLOG/readme_$n.cmd") :: $(echo "$bad" | wc -l) unexpected stderr line(s), first: $(echo "$bad" | head -1 | cut -c1-200)"
    elif grep -Eiq 'failed|error|traceback' "$RLOG/readme_$n.out"; then check "readme_line_$n" 1 "$(cat "$RLOG/readme_$n.cmd") :: $(grep -Eim1 'failed|error|traceback' "$RLOG/readme_$n.out")"
    else check "readme_line_$n" 0 "$(cut -c1-90 "$RLOG/readme_$n.cmd")"; fi
  done
  for n in $(seq "$i"); do
    if grep -q '^ros2 service call' "$RLOG/readme_$n.cmd"; then
      grep -q 'success=True' "$RLOG/readme_$n.out"
      check "readme_line_${n}_success_true" $? "$(grep -m1 -o 'Trigger_Response(.*' "$RLOG/readme_$n.out" | cut -c1-120)"
    fi
  done
  [ -s "$RLOG/final_state.out" ] && cp "$RLOG/final_state.out" "$RLOG/state.out" \
    && why=$(state_py "'%s force %.3f setpoint %s tool %.4f %.4f phase %s' % ('ok' if abs(s['force'] - $SP_F) <= max(0.05 * $SP_F, 0.5) and s['force_setpoint'] == $SP_F and abs(s['tool_position']['x'] - $SP_X) < 0.005 and abs(s['tool_position']['y'] - $SP_Y) < 0.005 else 'no', s['force'], s['force_setpoint'], s['tool_position']['x'], s['tool_position']['y'], s['phase_name'])" 2>&1)
  [ "${why%% *}" = ok ]; check readme_converged_to_last_setpoint $? "${why:-no state}"
  [ "$(sort -u "$RLOG/bg.rc" | tr -d '\n')" = 0 ] && ! grep -q 'process has died' "$RLOG"/readme_*.out
  check readme_background_clean_exit $? "exit codes $(tr '\n' ' ' <"$RLOG/bg.rc")"
}
for_each_rmw readme_block
finish
