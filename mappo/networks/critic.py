"""The centralised critic (paper Fig. 2, right): per-player values from the team's global state.

Per-player values (MAPPO's agent-specific global state). The reward has per-player shaping
terms (each player's velocity towards the ball), so the players of one team do not share one
return and one value per team would be a biased baseline for all but the team-average return.
The critic therefore predicts one value per player, V(s, i), from the global state s and the
index i of the player, in one batched pass over all players:

    own_i     = concat(ball, team[i])                      # [15]
    e_i       = encode_ff(own_i)                           # [E]
    entities  = [null, encode_team_ff(team[j]) for j, encode_opp_ff(opponents[k]) for k]
    c_i       = MHA(query_ff(e_i), entities, entities)     # [E]  (or pooling, see blocks)
    V(s, i)   = value_head(out_ff(value_ff(concat(e_i, c_i))))

The player's own row is also among the keys, which is harmless (it is in the query too) and
keeps the key set the same for every query. The global state is complete, so no entity is
masked. Permuting the team's rows permutes the values the same way; permuting the opponents
leaves them unchanged. Cost: N_team queries over 1 + N_team + N_opp keys per game.

`Critic.team_value` is the mean of the per-player values, for logging or a team-level baseline.
"""

from __future__ import annotations

from collections.abc import Mapping

import torch
from torch import nn

from football_env.observation import G_BALL, G_OPPONENTS, G_TEAM
from football_env.params import F_GLOBAL_BALL, F_GLOBAL_ENTITY
from mappo.config.learning import NetworkConfig
from mappo.networks.blocks import EntityEncoder, init_linear, mlp
from mappo.networks.linear import Linear


class Critic(nn.Module):
    """V(s, i) for every player i of a team, from that team's global state.

    forward(global_state) -> values:
        global_state[G_BALL]       # [..., 5]
        global_state[G_TEAM]       # [..., N_team, 10]
        global_state[G_OPPONENTS]  # [..., N_opp, 10]
        values                     # [..., N_team]

    Any leading axes (`[B]` games, `[T, B]` steps × games) are kept. Team sizes may change
    between calls: the weights do not depend on them.
    """

    def __init__(self, config: NetworkConfig | None = None):
        super().__init__()
        self.config = config = config or NetworkConfig()
        self.encoder = EntityEncoder(
            own_size=F_GLOBAL_BALL + F_GLOBAL_ENTITY,
            team_size=F_GLOBAL_ENTITY,
            opp_size=F_GLOBAL_ENTITY,
            config=config,
        )
        hidden = config.hidden_size
        self.value_ff = mlp(self.encoder.out_size, hidden, hidden, config.activation)
        self.out_ff = mlp(hidden, hidden, hidden, config.activation)
        self.value_head = init_linear(Linear(hidden, 1), gain=1.0)

    def forward(self, global_state: Mapping[str, torch.Tensor]) -> torch.Tensor:
        ball = global_state[G_BALL]  # [..., 5]
        team = global_state[G_TEAM]  # [..., N_team, 10]
        opponents = global_state[G_OPPONENTS]  # [..., N_opp, 10]
        lead = ball.shape[:-1]
        ball = ball.reshape(-1, 1, F_GLOBAL_BALL)  # [L, 1, 5]
        team = team.reshape(ball.shape[0], -1, F_GLOBAL_ENTITY)  # [L, N_team, 10]
        opponents = opponents.reshape(ball.shape[0], -1, F_GLOBAL_ENTITY)  # [L, N_opp, 10]
        own = torch.cat([ball.expand(-1, team.shape[1], -1), team], dim=-1)  # [L, N_team, 15]
        features = self.encoder(own, team, opponents, None)  # [L, N_team, 2E]
        values = self.value_head(self.out_ff(self.value_ff(features)))  # [L, N_team, 1]
        return values.reshape(*lead, team.shape[1])

    def team_value(self, global_state: Mapping[str, torch.Tensor]) -> torch.Tensor:
        """The mean over the team's players of the per-player values, `[...]`."""
        return self.forward(global_state).mean(dim=-1)
