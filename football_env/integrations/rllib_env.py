"""`FootballRLlibEnv`: one football_env game as an RLlib `MultiAgentEnv` (new API stack).

    from ray.rllib.algorithms.ppo import PPOConfig

    env_config = {"team_size": 2, "sides": "home", "opponent": "naive"}
    config = (
        PPOConfig()
        .environment(FootballRLlibEnv, env_config=env_config)
        .multi_agent(**team_policies(env_config))  # one policy per learning side
    )
    algo = config.build_algo()
    algo.train()

`register()` registers it under `ENV_NAME` too (`.environment("football_env", ...)`).

The env is `FootballParallelEnv` with the agents of the sides RLlib plays (`sides`: "home",
"away" or "both"); with one side learning, the other is the handcrafted team `opponent`
(`football_env.teams`, "naive" by default), played inside the env. The learning agents
keep football_env's names (`home_0`, `away_1`, ...), rewards and infos (`score`, `goals`,
and at the end `outcome`), and its `Box(-1, 1, (2,))` actions. Observations are flattened:
RLlib's default encoders take a `Box`, not football_env's `Dict`, so each agent sees one
float32 vector, the `Dict`'s entries concatenated in its key order (gymnasium's
`spaces.flatten`). Every episode ends by its time limit (`episode_length` steps): all
agents are truncated, never terminated, and the observation that comes with the end is the
episode's last (RLlib bootstraps from it, then resets).

`env_config` keys: `team_size` (players per side, 2 by default), `sides`, `opponent`,
`seed` (the opponent's, and the first episode's when RLlib's reset gives none; each env
runner and sub-env adds its index), and any `EnvParams` field (e.g. `episode_length`).
Needs ray[rllib] (`pip install -e ".[rllib]"`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from ray.rllib.env.multi_agent_env import MultiAgentEnv
from ray.rllib.utils.typing import MultiAgentDict
from ray.tune.registry import register_env

from football_env.observation import OBS_KEYS, Observation
from football_env.parallel_env import AgentID, FootballParallelEnv
from football_env.params import AWAY, HOME, TEAM_NAMES
from football_env.teams import Team, make_team

ENV_NAME = "football_env"
SIDES = {"home": (HOME,), "away": (AWAY,), "both": (HOME, AWAY)}
OPTIONS = ("team_size", "sides", "opponent", "seed")  # the env_config keys that are not params


def learning_teams(env_config: Mapping[str, Any]) -> tuple[int, ...]:
    """The teams (`HOME`, `AWAY`) that RLlib plays under `env_config`."""
    sides = env_config.get("sides", "home")
    if sides not in SIDES:
        raise ValueError(f"sides must be one of {', '.join(SIDES)}, got {sides!r}")
    return SIDES[sides]


def team_policy(agent_id: AgentID, episode: Any = None, **kwargs: Any) -> str:
    """RLlib's `policy_mapping_fn`: each player to its team's one shared policy (`home_3` ->
    `home`)."""
    return agent_id.rsplit("_", 1)[0]


def team_policies(env_config: Mapping[str, Any]) -> dict[str, Any]:
    """`AlgorithmConfig.multi_agent` arguments: one policy (RLModule) per learning side,
    named after it and shared by its players."""
    return {
        "policies": {TEAM_NAMES[team] for team in learning_teams(env_config)},
        "policy_mapping_fn": team_policy,
    }


def register(name: str = ENV_NAME) -> None:
    """Register `FootballRLlibEnv` with Ray Tune's registry, for configs that name it."""
    register_env(name, FootballRLlibEnv)


class FootballRLlibEnv(MultiAgentEnv):
    """One game of `team_size` against `team_size`, the sides in `env_config["sides"]`
    played by RLlib and any other side by the handcrafted team `env_config["opponent"]`."""

    def __init__(self, env_config: Mapping[str, Any] | None = None) -> None:
        super().__init__()
        config = dict(env_config or {})
        overrides = {key: value for key, value in config.items() if key not in OPTIONS}
        self.game = FootballParallelEnv(team_size=config.get("team_size", 2), **overrides)
        self.params = self.game.params
        self.learning = learning_teams(config)
        offset = getattr(env_config, "worker_index", 0) * 1000 + getattr(
            env_config, "vector_index", 0
        )  # RLlib's EnvContext: which env runner and sub-env this is
        self._seed = config.get("seed", 0) + offset
        self._next_seed: int | None = self._seed
        self.bot: Team | None = None
        if len(self.learning) < 2:
            opponent = AWAY if self.learning == (HOME,) else HOME
            self.bot = make_team(
                config.get("opponent", "naive"), self.params, opponent, seed=self._seed
            )
            self._bot_agents = self._team_agents(opponent)
        self._players = [agent for team in self.learning for agent in self._team_agents(team)]
        self.possible_agents = list(self._players)
        self.agents = list(self._players)
        self._dict_spaces = {agent: self.game.observation_space(agent) for agent in self._players}
        self.observation_spaces = {
            agent: spaces.flatten_space(space) for agent, space in self._dict_spaces.items()
        }
        self.action_spaces = {agent: self.game.action_space(agent) for agent in self._players}
        self._last: dict[AgentID, Observation] = {}

    def reset(  # type: ignore[override]  # RLlib's per-agent infos, not gymnasium's one dict
        self, *, seed: int | None = None, options: dict | None = None
    ) -> tuple[MultiAgentDict, MultiAgentDict]:
        if seed is None:  # the first episode is seeded; later ones follow from it
            seed, self._next_seed = self._next_seed, None
        self._last, infos = self.game.reset(seed=seed, options=options)
        if self.bot is not None:
            self.bot.reset()
        self.agents = list(self._players)
        return self._flat(self._last), self._mine(infos)

    def step(  # type: ignore[override]  # gymnasium's single-agent step, overridden by RLlib's
        self, action_dict: MultiAgentDict
    ) -> tuple[MultiAgentDict, MultiAgentDict, MultiAgentDict, MultiAgentDict, MultiAgentDict]:
        actions: dict[AgentID, np.ndarray] = {str(agent): a for agent, a in action_dict.items()}
        if self.bot is not None:
            bot_actions = self.bot.act(self._team_observation(self._bot_agents))[0]
            actions.update(zip(self._bot_agents, bot_actions, strict=True))
        self._last, rewards, terminated, truncated, infos = self.game.step(actions)
        done = any(truncated.values())
        if done:
            self.agents = []
        return (
            self._flat(self._last),
            self._mine(rewards),
            {**self._mine(terminated), "__all__": False},
            {**self._mine(truncated), "__all__": done},
            self._mine(infos),
        )

    def _team_agents(self, team: int) -> list[AgentID]:
        return [
            agent for agent in self.game.possible_agents if team_policy(agent) == TEAM_NAMES[team]
        ]

    def _mine(self, per_agent: Mapping[AgentID, Any]) -> MultiAgentDict:
        """The entries of the agents RLlib plays."""
        return {agent: per_agent[agent] for agent in self._players}

    def _flat(self, obs: Mapping[AgentID, Observation]) -> MultiAgentDict:
        return {
            agent: np.asarray(spaces.flatten(space, obs[agent]))
            for agent, space in self._dict_spaces.items()
        }

    def _team_observation(self, agents: list[AgentID]) -> Observation:
        """The last observations of `agents` (one team) as `[1, N_team, ...]` arrays, as a
        handcrafted team reads them."""
        return {
            key: np.stack([self._last[agent][key] for agent in agents])[None] for key in OBS_KEYS
        }
