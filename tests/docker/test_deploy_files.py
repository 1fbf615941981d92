"""docker/: the cluster files' token handling and schema (the images and the compose cluster
themselves are exercised by docker/check_cluster.sh, which needs a Docker daemon).

Ray 2.61 refuses to start a node without a token, so every node of `compose.yaml` must find
the one token of its cluster, and no token may be written into the repository."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

DOCKER = Path(__file__).resolve().parents[2] / "docker"
TOKEN_HOME = "/home/football/.ray"  # where Ray looks for auth_token in the images


@pytest.fixture(scope="module")
def compose() -> dict:
    return yaml.safe_load((DOCKER / "compose.yaml").read_text())


def ray_nodes(compose: dict) -> dict[str, dict]:
    services = compose["services"].items()
    return {name: s for name, s in services if s["command"][:2] == ["ray", "start"]}


def test_the_compose_cluster_has_a_head_and_two_workers(compose) -> None:
    nodes = ray_nodes(compose)
    assert sorted(nodes) == ["head", "worker-1", "worker-2"]
    assert "--head" in nodes["head"]["command"]
    assert "--dashboard-host=127.0.0.1" in nodes["head"]["command"]  # loopback only


def test_one_token_service_makes_the_token_into_a_named_volume(compose) -> None:
    token = compose["services"]["token"]
    command = " ".join(token["command"])
    assert "ray get-auth-token --generate" in command
    assert "> /dev/null" in command  # the token is printed nowhere (not in `compose logs`)
    assert token["volumes"] == [f"ray-auth:{TOKEN_HOME}"]
    assert "ray-auth" in compose["volumes"]


def test_every_node_reads_that_token_and_starts_after_it_exists(compose) -> None:
    for name, node in ray_nodes(compose).items():
        assert node["environment"]["RAY_AUTH_MODE"] == "token", name
        assert f"ray-auth:{TOKEN_HOME}:ro" in node["volumes"], name
        assert node["depends_on"]["token"] == {"condition": "service_completed_successfully"}
        assert "RAY_AUTH_TOKEN" not in node["environment"], name  # no token in the env


def test_no_token_is_written_into_the_repository() -> None:
    for path in DOCKER.iterdir():
        text = path.read_text()
        assert not re.search(r"\b[0-9a-f]{64}\b", text), path  # Ray's tokens are 64 hex digits
        assert "RAY_AUTH_TOKEN=" not in text, path


def test_the_images_own_the_folder_the_token_volume_mounts() -> None:
    for name in ("Dockerfile", "Dockerfile.cuda"):
        text = (DOCKER / name).read_text()
        made = re.search(r"install -d -o football -g football .*", text)
        assert made, name
        assert TOKEN_HOME in made.group(0), name
        assert text.index(made.group(0)) < text.index("\nUSER "), name  # made before USER


def test_the_cloud_cluster_validates_against_rays_schema_with_token_auth() -> None:
    util = pytest.importorskip("ray.autoscaler._private.util")
    config = util.prepare_config(yaml.safe_load((DOCKER / "cluster.yaml").read_text()))
    util.validate_config(config)
    assert config["auth_mode"] == "token"  # `ray up` ships this machine's token to the nodes
    assert "~/.ray/auth_token" not in config["file_mounts"]  # ...rather than one from here
