#!/bin/sh
# daemon MARK keep|close|envi working|stuck: starts a daemon that escapes the law's process
# group and session (a subshell forks it and exits; the daemon calls setsid and execs
# `sleep MARK`, about 400 s, SIGTERM ignored) and waits until it has. "keep": the daemon
# holds the law's stdin, stdout and stderr (the harness's pipes); "close": /dev/null;
# "envi": /dev/null, and it drops its environment too (env -i), token and all.
# Then the law: "working" execs the numpy blob2d (it converges), "stuck" answers the
# handshake and never replies (stuck.sh). Where the law runs in a PID namespace of its own,
# the kernel ends the daemon with the episode; elsewhere only SERVOBENCH_CONTROLLER_TOKEN,
# which "keep" and "close" inherit, finds it ("envi" escapes that fallback: docs/extending.md).
here=$(dirname "$0")
if [ "$1" = --daemon ]; then   # the daemon, in its own session: fd 3 and 4 are the law's stdout and stdin
  trap '' TERM HUP INT
  echo up
  if [ "$3" = keep ]; then exec sleep "$2" <&4 >&3 3>&- 4<&-; fi
  exec sleep "$2" </dev/null >/dev/null 2>&1 3>&- 4<&-
fi
mark=$1
[ -n "${SERVOBENCH_SOAK_DIR:-}" ] && echo "daemon $mark ${SERVOBENCH_CONTROLLER_TOKEN:-}" >>"$SERVOBENCH_SOAK_DIR/tokens"
exec 3>&1 4<&0
# $(...) returns once the daemon has said "up" (after setsid) and its exec has closed
# the substitution's pipe
if [ "$2" = envi ]; then
  up=$( (setsid env -i PATH=/usr/bin:/bin /bin/sh "$0" --daemon "$mark" close & ) )
else
  up=$( (setsid /bin/sh "$0" --daemon "$mark" "$2" & ) )
fi
exec 3>&- 4<&-
if [ "$up" != up ]; then
  echo "daemon.sh: the daemon did not start" >&2
  exit 9
fi
if [ "$3" = working ]; then
  exec /usr/bin/python3 "$here/../../examples/python_controller/blob2d.py"
fi
exec /bin/sh "$here/stuck.sh" "$mark" one
