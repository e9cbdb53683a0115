#!/usr/bin/env bash
# Pair coaxsim with ArduPilot SITL (ArduCopter, CoaxCopter frame, JSON backend).
#
#   scripts/sitl.sh                 # start coaxsim's physics server; print how to start SITL
#   ARDUCOPTER_BIN=/path/to/arducopter scripts/sitl.sh [extra SITL args]
#                                   # also start ArduCopter SITL against it (MAVLink on TCP 5760)
#
# Environment: INSTANCE (default 0) shifts every port by 10*INSTANCE; COAXSIM (default: the
# release binary, built if missing). ArduCopter writes eeprom.bin and logs/ into a scratch dir.
set -euo pipefail
cd "$(dirname "$0")/.."
INSTANCE="${INSTANCE:-0}"
COAXSIM="${COAXSIM:-target/release/coaxsim}"
[ -x "$COAXSIM" ] || cargo build --release --bin coaxsim

"$COAXSIM" run --sitl ardupilot --instance "$INSTANCE" &
COAX_PID=$!
SITL_PID=""
cleanup() {
    # Stop SITL first: it does not exit on SIGTERM while it waits for a physics reply.
    if [ -n "$SITL_PID" ]; then kill -TERM "$SITL_PID" 2>/dev/null || true; sleep 1; kill -KILL "$SITL_PID" 2>/dev/null || true; fi
    kill -TERM "$COAX_PID" 2>/dev/null || true
    wait "$COAX_PID" 2>/dev/null || true
}
trap cleanup EXIT INT TERM

if [ -z "${ARDUCOPTER_BIN:-}" ]; then
    cat <<MSG
coaxsim is serving SITL physics on UDP $((9002 + 10 * INSTANCE)) (true state on TCP $((6760 + 10 * INSTANCE))).
Start ArduCopter against it, for example:
  sim_vehicle.py -v ArduCopter -f coaxcopter --model JSON:127.0.0.1 -I $INSTANCE \\
      --add-param-file=$PWD/params/ardupilot_coax.parm
or set ARDUCOPTER_BIN to an arducopter SITL binary and run this script again.
Press Ctrl-C to stop.
MSG
    wait "$COAX_PID"
    exit $?
fi

WORK="$(mktemp -d)"
( cd "$WORK" && exec "$ARDUCOPTER_BIN" --model JSON:127.0.0.1 --speedup 1 -I "$INSTANCE" \
    --defaults "$OLDPWD/params/ardupilot_coax.parm" -w "$@" ) &
SITL_PID=$!
echo "ArduCopter SITL (pid $SITL_PID) in $WORK: connect a ground station to TCP $((5760 + 10 * INSTANCE))"
wait "$SITL_PID"
