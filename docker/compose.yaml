# A Ray cluster on one machine: a head and two worker containers of docker/Dockerfile.
#   docker compose -f docker/compose.yaml up -d --build
#   docker compose -f docker/compose.yaml exec head ray status
#   docker compose -f docker/compose.yaml exec head \
#     python -m mappo.train experiment=paper_polyak system=cluster
#   docker compose -f docker/compose.yaml cp head:/home/football/app/outputs ./outputs
#   docker compose -f docker/compose.yaml down
# The dashboard listens on the head's loopback only (use `exec head ray ...` to reach it).
x-node: &node
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: football-marl:cpu
  shm_size: 2gb  # Ray's object store lives in /dev/shm (Docker's default is 64 MB)

services:
  head:
    <<: *node
    hostname: head
    command: ["ray", "start", "--head", "--port=6379", "--dashboard-host=127.0.0.1", "--block"]
  worker-1:
    <<: *node
    command: ["ray", "start", "--address=head:6379", "--block"]
    depends_on: [head]
  worker-2:
    <<: *node
    command: ["ray", "start", "--address=head:6379", "--block"]
    depends_on: [head]
