#!/usr/bin/env bash
# The Docker cluster, exercised: build the CPU image, start docker/compose.yaml (a head and two
# workers sharing one Ray token), train the smoke preset on it with system=cluster, kill a
# worker container mid-run, check that the run finished with its checkpoints, evaluations and
# wandb run, resume it once, and tear everything down. Prints how long each step took.
#   docker/check_cluster.sh
# Needs a Docker daemon (DOCKER_HOST is honoured) and `docker compose` or `docker-compose`.
# TORCH_FIND_LINKS=<folder URL>: where the image build's pip looks for the torch wheel instead
# of the torch CPU index, for machines whose builds cannot reach it (unset: the image is built
# as users build it). CI does not run this (it builds an image and runs three containers).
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
cleanup() { compose down -v --remove-orphans >/dev/null 2>&1 || true; }
trap cleanup EXIT

build_args=()
if [[ -n "${TORCH_FIND_LINKS:-}" ]]; then
    build_args+=(--build-arg "TORCH_FIND_LINKS=$TORCH_FIND_LINKS" --build-arg TORCH_INDEX_URL=)
fi
docker build --network host "${build_args[@]}" -f docker/Dockerfile -t football-marl:cpu . \
    >/dev/null || fail "the image did not build"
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
train=(python -m mappo.train experiment=smoke system=cluster system.num_workers=4
    "hydra.run.dir=$run_dir")
in_head "${train[@]}" iterations=40 >"/tmp/$project.train.log" 2>&1 &
job=$!
for _ in $(seq 300); do
    grep -q "iteration 10:" "/tmp/$project.train.log" && break
    kill -0 "$job" 2>/dev/null || break
    sleep 1
done
grep -q "iteration 10:" "/tmp/$project.train.log" || fail "training did not reach update 10"
compose kill worker-1 >/dev/null
step "trained 10 updates, killed worker-1"
wait "$job" || fail "the run did not survive losing worker-1 (/tmp/$project.train.log)"
grep -q "died" "/tmp/$project.train.log" || fail "no worker was lost: the check checked nothing"
step "the run finished on 2 nodes"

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
