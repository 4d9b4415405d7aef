#!/bin/sh
# stuck MARK [one|tree]: answers the handshake, then never replies: it sleeps MARK seconds
# (about 400; the marker names it in the process table), ignoring SIGTERM, SIGHUP and
# SIGINT (and so do its sleeps); "tree" starts a second sleeper in the background first.
mark=$1
[ -n "${SERVOBENCH_SOAK_DIR:-}" ] && echo "stuck $mark ${SERVOBENCH_CONTROLLER_TOKEN:-}" >>"$SERVOBENCH_SOAK_DIR/tokens"
trap '' TERM HUP INT
read -r hello
echo '{"protocol": "servobench.controller/1"}'
if [ "${2:-one}" = tree ]; then sleep "$mark" & fi
sleep "$mark"
