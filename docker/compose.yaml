# A Ray cluster on one machine: a head and two worker containers of docker/Dockerfile.
#   docker compose -f docker/compose.yaml up -d --build
#   docker compose -f docker/compose.yaml exec head ray status
#   docker compose -f docker/compose.yaml exec head \
#     python -m mappo.train experiment=paper_polyak system=cluster
#   docker cp "$(docker compose -f docker/compose.yaml ps -q head)":/home/football/app/outputs .
# (Compose v1: `docker-compose` for `docker compose`, the same commands.)
#   docker compose -f docker/compose.yaml down        # `down -v` also deletes the token
# Ray 2.61 authenticates every node and client with one token per cluster: the `token`
# service makes it once (`ray get-auth-token --generate`, printed nowhere) in the named
# volume `ray-auth`, which every node mounts read-only at ~/.ray, where Ray looks for
# ~/.ray/auth_token; an `exec` in the head (the training job) reads it there too. The token
# is never in the repository or in the containers' environment.
# The dashboard listens on the head's loopback only (use `exec head ray ...` to reach it).
x-node: &node
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: football-marl:cpu
  shm_size: 2gb  # Ray's object store lives in /dev/shm (Docker's default is 64 MB)
  environment:
    RAY_AUTH_MODE: token
  volumes:
    - ray-auth:/home/football/.ray:ro

services:
  token:
    <<: *node
    # the volume keeps the token across `down` and `up`; a new one only when it is empty
    command: ["sh", "-c", "ray get-auth-token --generate > /dev/null"]
    volumes:
      - ray-auth:/home/football/.ray
  head:
    <<: *node
    hostname: head
    command: ["ray", "start", "--head", "--port=6379", "--dashboard-host=127.0.0.1", "--block"]
    depends_on:
      token:
        condition: service_completed_successfully
  worker-1:
    <<: *node
    command: ["ray", "start", "--address=head:6379", "--block"]
    depends_on:
      token:
        condition: service_completed_successfully
      head:
        condition: service_started
  worker-2:
    <<: *node
    command: ["ray", "start", "--address=head:6379", "--block"]
    depends_on:
      token:
        condition: service_completed_successfully
      head:
        condition: service_started

volumes:
  ray-auth:
