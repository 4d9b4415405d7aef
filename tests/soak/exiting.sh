#!/bin/sh
# exiting MARK handshake|cycle|cycles|background: exits with a status of its own.
#   handshake:  answers the handshake and exits 3 at once;
#   cycle:      answers the handshake, reads the first observation, says "bye" on stderr, exits 3;
#   cycles:     answers three cycles with a zero twist, reads the fourth observation, exits 4;
#   background: like cycle (exit 5), leaving a background `sleep MARK` (about 400 s) that
#               holds its stdout and stderr, so the harness's pipe sees no end of file.
mark=$1
[ -n "${SERVOBENCH_SOAK_DIR:-}" ] && echo "exiting $mark ${SERVOBENCH_CONTROLLER_TOKEN:-}" >>"$SERVOBENCH_SOAK_DIR/tokens"
read -r hello
echo '{"protocol": "servobench.controller/1"}'
case $2 in
  handshake) exit 3 ;;
  cycle) read -r o; echo "exiting: bye" >&2; exit 3 ;;
  cycles)
    for k in 1 2 3; do
      read -r o
      echo '{"twist_E": [0, 0, 0, 0, 0, 0]}'
    done
    read -r o
    echo "exiting: bye after 3 cycles" >&2
    exit 4 ;;
  background) sleep "$mark" & read -r o; echo "exiting: bye, my child stays" >&2; exit 5 ;;
esac
exit 1
