# A Ray cluster on AWS for the paper's runs: a GPU head (the learner actor takes its GPU,
# system.learner_gpu=auto) and CPU workers for the rollout actors, all in this project's
# images. Values marked PLACEHOLDER are yours to set (registry, region, AMI, instance types).
#   ray up docker/cluster.yaml
#   ray dashboard docker/cluster.yaml   # forwards the head's dashboard to 127.0.0.1:8265
#   ray job submit --address http://127.0.0.1:8265 --working-dir . -- \
#     python -m mappo.train experiment=paper_polyak system=cluster
#   ray down docker/cluster.yaml
cluster_name: football-marl
max_workers: 4
# Ray 2.61 authenticates every node and client with one token per cluster. `ray up` ships this
# machine's token (~/.ray/auth_token, or $RAY_AUTH_TOKEN_PATH, made by the first `ray up` when
# there is none) to the head, which hands it to every worker it starts; `ray dashboard` and
# `ray job submit` from this machine then use the same file. Nothing here holds the token.
auth_mode: token

docker:
  head_image: PLACEHOLDER.dkr.ecr.us-west-2.amazonaws.com/football-marl:cuda  # docker/Dockerfile.cuda
  worker_image: PLACEHOLDER.dkr.ecr.us-west-2.amazonaws.com/football-marl:cpu  # docker/Dockerfile
  container_name: football-marl
  pull_before_run: true
  run_options:
    - --ulimit nofile=65536:65536

provider:
  type: aws
  region: us-west-2  # PLACEHOLDER
  cache_stopped_nodes: false

auth:
  ssh_user: ubuntu  # the AMI's login user

available_node_types:
  head:
    resources: {}
    node_config:
      InstanceType: g5.2xlarge  # PLACEHOLDER: 1 GPU, 8 vCPUs
      ImageId: ami-PLACEHOLDER  # an AMI with Docker and the NVIDIA driver (a Deep Learning AMI)
  cpu_worker:
    min_workers: 2
    max_workers: 4
    resources: {}
    node_config:
      InstanceType: c6i.4xlarge  # PLACEHOLDER: 16 vCPUs, room for the 10 rollout workers
      ImageId: ami-PLACEHOLDER

head_node_type: head

file_mounts: {}

# Run in every container once it starts: the images already hold the project, so this only
# checks that it imports.
setup_commands:
  - python -c "import football_env, league, mappo"

head_start_ray_commands:
  - ray stop
  - ray start --head --port=6379 --dashboard-host=127.0.0.1 --autoscaling-config=~/ray_bootstrap_config.yaml

worker_start_ray_commands:
  - ray stop
  - ray start --address=$RAY_HEAD_IP:6379
