#!/usr/bin/env bash
# The Docker cluster, exercised: build the CPU image, start docker/compose.yaml (a head and two
# workers sharing one Ray token), train the smoke preset on it with system=cluster, kill a
# worker container mid-run, check that the run got back to its four workers and finished with
# its checkpoints, evaluations and wandb run, resume it once, and tear everything down. Prints
# how long each step took. Its waits scale with how fast the first updates came.
#   docker/check_cluster.sh
# Needs a Docker daemon (DOCKER_HOST is honoured) and `docker compose` or `docker-compose`.
# TORCH_FIND_LINKS=<folder URL or folder>: where the image build's pip takes the torch CPU
# wheel instead of the torch CPU index, for machines whose builds cannot reach it (a folder is
# served on 127.0.0.1 for the build; unset: the image is built as users build it). CI does
# not run this (it builds an image and runs three containers).
set -euo pipefail
cd "$(dirname "$0")/.."

project="football-check-$$"
run_dir=outputs/check_cluster
if docker compose version >/dev/null 2>&1; then
    compose_cmd=(docker compose)
else
    compose_cmd=(docker-compose)
fi
compose() { "${compose_cmd[@]}" -p "$project" -f docker/compose.yaml "$@"; }
in_head() { compose exec -T head "$@"; }

started=$SECONDS
step_started=$SECONDS
step() {  # step NAME: the time since the previous step, then NAME
    printf '%6ds  %s\n' $((SECONDS - step_started)) "$1"
    step_started=$SECONDS
}
fail() {
    echo "check_cluster: $*" >&2
    compose logs --tail 40 >&2 || true
    exit 1
}
server=
cleanup() {
    if [[ -n "$server" ]]; then kill "$server" 2>/dev/null || true; server=; fi
    compose down -v --remove-orphans >/dev/null 2>&1 || true
}
trap cleanup EXIT

# seconds until the training log ($1) has the line of update $2, or 0 once $3 s have passed
# (or the job has ended)
await_update() {
    local begin=$SECONDS
    until grep -q "iteration $2:" "$1"; do
        ((SECONDS - begin < $3)) && kill -0 "$job" 2>/dev/null || { echo 0; return; }
        sleep 1
    done
    echo $((SECONDS - begin + 1))
}

build_args=()
links=${TORCH_FIND_LINKS:-}
if [[ -d "$links" ]]; then  # a folder: the build (on the host's network) reads it over HTTP
    port=$((20000 + $$ % 20000))
    python3 -m http.server --bind 127.0.0.1 --directory "$links" "$port" >/dev/null 2>&1 &
    server=$!
    links="http://127.0.0.1:$port/"
    sleep 1
fi
if [[ -n "$links" ]]; then
    build_args+=(--build-arg "TORCH_FIND_LINKS=$links")
fi
docker build --network host "${build_args[@]}" -f docker/Dockerfile -t football-marl:cpu . \
    >"/tmp/$project.build.log" 2>&1 || fail "the image did not build: $(grep -m1 'football-marl image' "/tmp/$project.build.log" || tail -n 3 "/tmp/$project.build.log")"
step "built football-marl:cpu"

compose up -d --no-build || fail "the cluster did not start"
for _ in $(seq 60); do
    nodes=$(in_head python -c "import ray; ray.init(address='auto', logging_level='ERROR'); \
print(sum(n['Alive'] for n in ray.nodes()))" 2>/dev/null || echo 0)
    [[ "$nodes" == 3 ]] && break
    sleep 2
done
[[ "$nodes" == 3 ]] || fail "the cluster has $nodes of 3 nodes"
step "3 nodes joined with one token"

# 4 rollout workers on 6 CPUs; losing a worker node (2 CPUs) leaves room for 3 of them
train=(python -m mappo.train experiment=smoke system=cluster rollout.num_workers=4
    "hydra.run.dir=$run_dir")
log="/tmp/$project.train.log"
in_head "${train[@]}" iterations=40 >"$log" 2>&1 &
job=$!
# the first update waits for four workers' first fragments (minutes on a busy machine); the
# next ones set the pace
[[ $(await_update "$log" 1 1800) != 0 ]] || fail "training did not reach update 1 ($log)"
pace=$(await_update "$log" 3 900)
[[ $pace != 0 ]] || fail "training did not reach update 3 ($log)"
[[ $(await_update "$log" 10 $((pace * 4 * 3 + 60))) != 0 ]] ||
    fail "training did not reach update 10 within 3 times its pace ($pace s per 2 updates)"
compose kill worker-1 >/dev/null
step "trained 10 updates ($pace s per 2), killed worker-1"
wait "$job" || fail "the run did not survive losing worker-1 ($log)"
grep -q "died" "$log" || fail "no worker was lost: the check checked nothing"
workers=$(in_head python -c "import json; rows = [json.loads(l) for l in \
open('$run_dir/metrics.jsonl')]; print(int(rows[-1]['train/workers_delivering']))")
[[ "$workers" == 4 ]] || fail "the run ended with $workers of its 4 workers delivering ($log)"
step "the run finished on 2 nodes, back at 4 workers"

in_head test -f "$run_dir/eval.csv" || fail "no eval.csv"
in_head sh -c "ls $run_dir/checkpoints/*.pt" >/dev/null || fail "no checkpoint"
in_head sh -c "ls -d $run_dir/wandb/offline-run-*" >/dev/null || fail "no wandb run"
in_head "${train[@]}" iterations=45 "resume=$run_dir" >"/tmp/$project.resume.log" 2>&1 ||
    fail "the resumed run failed (/tmp/$project.resume.log)"
grep -q "resumed from .* at iteration 40" "/tmp/$project.resume.log" ||
    fail "the resume did not continue from update 40"
grep -q "iteration 45:" "/tmp/$project.resume.log" || fail "the resumed run did not reach 45"
step "checkpoint, evaluation, wandb run; resumed 40 -> 45"

cleanup
step "torn down"
printf '%6ds  in all\n' $((SECONDS - started))
