"""The layers docs/architecture.md draws: no module imports from a layer above its own,
between the packages and among rcss_bridge's folders."""

from __future__ import annotations

import ast
from collections.abc import Callable, Mapping
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("football_env", "rcss_bridge", "league", "mappo")  # bottom to top
RCSS_LAYERS = ("protocol", "server", "perception", "contract", "naive", "env")  # the same
LayerOf = Callable[[tuple[str, ...]], "str | None"]


def imports(source: str) -> list[str]:
    """The absolute module names `source` imports (type-checking imports included)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append(node.module)
    return found


def upward(ranks: tuple[str, ...], layer_of: LayerOf, sources: Mapping[str, str]) -> list[str]:
    """`module imports other` for each import of a module (by dotted name, its source)
    from a layer ranked above its own."""
    rank = {name: i for i, name in enumerate(ranks)}
    wrong = []
    for name, source in sources.items():
        own = layer_of(tuple(name.split(".")))
        for other in imports(source):
            theirs = layer_of(tuple(other.split(".")))
            if own in rank and theirs in rank and rank[theirs] > rank[own]:
                wrong.append(f"{name} imports {other}")
    return wrong


def package(parts: tuple[str, ...]) -> str | None:
    return parts[0]


def rcss_folder(parts: tuple[str, ...]) -> str | None:
    return parts[1] if parts[0] == "rcss_bridge" and len(parts) > 1 else None


def modules(top: str) -> dict[str, str]:
    return {
        ".".join(path.relative_to(ROOT).with_suffix("").parts): path.read_text()
        for path in (ROOT / top).rglob("*.py")
    }


@pytest.mark.parametrize(
    ("ranks", "layer_of", "tops"),
    [(PACKAGES, package, PACKAGES), (RCSS_LAYERS, rcss_folder, ("rcss_bridge",))],
    ids=["packages", "rcss_bridge"],
)
def test_no_module_imports_from_a_layer_above_its_own(ranks, layer_of, tops):
    sources = {name: text for top in tops for name, text in modules(top).items()}
    assert len(sources) > 20
    assert upward(ranks, layer_of, sources) == []


def test_the_check_finds_an_upward_import():
    sources = {
        "football_env.probe": "from mappo.train import main\nimport numpy\n",
        "mappo.probe": "from football_env.params import EnvParams\n",
        "rcss_bridge.protocol.probe": "if True:\n    from rcss_bridge.env.game import RcssGame\n",
    }
    assert upward(PACKAGES, package, sources) == ["football_env.probe imports mappo.train"]
    assert upward(RCSS_LAYERS, rcss_folder, sources) == [
        "rcss_bridge.protocol.probe imports rcss_bridge.env.game"
    ]
