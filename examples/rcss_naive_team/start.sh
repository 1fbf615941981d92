#!/bin/sh
# The rcss naive team (rcss_bridge.naive) as an external RoboCup team: one program per player,
# started the way helios-base's start.sh starts its players, so that
#   python -m mappo.evaluate simulator=rcss "teams=[rcss_naive,'ext_naive:ext=examples/rcss_naive_team/start.sh']"
# exercises the same path as a real base team. Options (helios-base's): -h HOST -p PORT
# -P OLCOACH_PORT (no coach here) -t TEAMNAME -n NUMBER. The players run in the background
# and the script returns, as helios-base's does. PYTHON picks the interpreter (python3).
host=127.0.0.1
port=6000
team=naive_ext
number=11
while [ $# -gt 0 ]; do
  case $1 in
    -h|--host) host=$2; shift ;;
    -p|--port) port=$2; shift ;;
    -P|--coach-port) shift ;;
    -t|--teamname) team=$2; shift ;;
    -n|--number) number=$2; shift ;;
    *) echo "invalid option \"$1\"" 1>&2; exit 1 ;;
  esac
  shift
done
python=${PYTHON:-python3}
i=1
while [ $i -le "$number" ]; do
  "$python" -m rcss_bridge.naive_client --host "$host" --port "$port" --team "$team" &
  i=$((i + 1))
done
