# Shell helpers the .ci scripts share (sourced, not run).

# wait_for CMD...: runs CMD every 0.1 s until it succeeds (return 0) or 20 s have passed
# (return 1). With WAIT_PID set, gives up early when that process has ended.
wait_for() {
  for _ in $(seq 200); do
    "$@" >/dev/null 2>&1 && return 0
    if [ -n "${WAIT_PID:-}" ] && ! kill -0 "$WAIT_PID" 2>/dev/null; then return 1; fi
    sleep 0.1
  done
  return 1
}
