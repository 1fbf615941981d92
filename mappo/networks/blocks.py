"""Building blocks shared by the policy and the critic: MLP blocks and the entity encoder.

The entity encoder is the left half of the paper's Fig. 2. One "own" row per query (for the
policy the player's own state and the ball, for the critic the ball and one player of the team)
goes through `encode_ff`; every teammate and opponent goes through `encode_team_ff` or
`encode_opp_ff`; the entity embeddings are aggregated into one context vector per query, and the
encoder returns `concat(encode embedding, context)`.

Aggregation (`NetworkConfig.encoder`):

- "attention": multi-head attention with the query `query_ff(encode embedding)` over the entity
  embeddings (keys = values), masked by visibility (`EntityAttention`).
- "feedforward": `pool_ff(concat(masked mean, masked max))` of the entity embeddings; the same
  context for every query. The paper's ablation.

The entity set always contains one learned "null" token in front of the real entities. It is
never masked, so a set in which nothing is visible (or which is empty, as the teammates of a
1v1 player) still has a well-defined softmax, mean and max: no NaN, and "nothing seen" is a
learned input rather than a special case. Entities enter only through permutation-invariant
aggregations and the cost is linear in the number of entities per query.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from mappo.config.learning import Activation, NetworkConfig
from mappo.networks.linear import Linear

HIDDEN_GAIN = math.sqrt(2.0)  # orthogonal-init gain of layers followed by ReLU (and SiLU)


def make_activation(name: Activation) -> nn.Module:
    """The activation module called `name` ("relu" or "silu")."""
    if name == "relu":
        return nn.ReLU()
    if name == "silu":
        return nn.SiLU()
    raise ValueError(f"unknown activation {name!r}; expected 'relu' or 'silu'")


def init_linear(layer: Linear, *, gain: float) -> Linear:
    """Orthogonal weights with `gain` and zero bias (as in MAPPO); returns `layer`."""
    nn.init.orthogonal_(layer.weight, gain=gain)
    nn.init.zeros_(layer.bias)
    return layer


def mlp(in_size: int, hidden_size: int, out_size: int, activation: Activation) -> nn.Sequential:
    """A 2-layer block: Linear → activation → Linear → activation, `[..., in] -> [..., out]`."""
    return nn.Sequential(
        init_linear(Linear(in_size, hidden_size), gain=HIDDEN_GAIN),
        make_activation(activation),
        init_linear(Linear(hidden_size, out_size), gain=HIDDEN_GAIN),
        make_activation(activation),
    )


def masked_mean_max(
    embeddings: torch.Tensor, visible: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Mean and max of the visible rows of each set.

    embeddings  # [L, K, E]
    visible     # [L, K] bool; at least one True per row
    returns     # ([L, E], [L, E])
    """
    weight = visible.to(embeddings.dtype).unsqueeze(-1)  # [L, K, 1]
    mean = (embeddings * weight).sum(dim=1) / weight.sum(dim=1)
    hidden = torch.finfo(embeddings.dtype).min
    maximum = embeddings.masked_fill(~visible.unsqueeze(-1), hidden).amax(dim=1)
    return mean, maximum


class EntityAttention(nn.Module):
    """Multi-head attention of a few queries over many entities, without projecting the keys.

    The same function and parameters as `nn.MultiheadAttention(E, H)` with keys = values =
    entities, rearranged for Q queries ≪ K entities. Per head h with W_q,h, W_k,h, W_v,h `[d, E]`
    (d = E / H):

        score_hj = (W_q,h q + b_q,h) · (W_k,h e_j + b_k,h) / √d
                 = (W_k,hᵀ (W_q,h q + b_q,h) / √d) · e_j + const_h   (const cancels in softmax)
        out_h    = Σ_j α_hj (W_v,h e_j + b_v,h) = W_v,h (Σ_j α_hj e_j) + b_v,h

    so the query is mapped into entity space once instead of every entity into key and value
    space: O(Q·H·K·E) instead of O(K·E²) per set. There is no key bias (it cancels).

    forward(query, entities, visible):
        query     # [L, Q, E]
        entities  # [L, K, E]
        visible   # [L, K] bool, at least one True per row
        returns   # [L, Q, E]
    """

    def __init__(self, embed_size: int, num_heads: int):
        super().__init__()
        self.num_heads = num_heads
        self.head_size = embed_size // num_heads
        self.q_proj = Linear(embed_size, embed_size)
        self.k_weight = nn.Parameter(torch.empty(embed_size, embed_size))
        self.v_proj = Linear(embed_size, embed_size)
        self.out_proj = init_linear(Linear(embed_size, embed_size), gain=1.0)
        for weight in (self.q_proj.weight, self.k_weight, self.v_proj.weight):
            nn.init.xavier_uniform_(weight)
        nn.init.zeros_(self.q_proj.bias)
        nn.init.zeros_(self.v_proj.bias)

    def forward(
        self, query: torch.Tensor, entities: torch.Tensor, visible: torch.Tensor
    ) -> torch.Tensor:
        rows, num_queries, embed = query.shape
        heads, head_size = self.num_heads, self.head_size
        q = self.q_proj(query).view(rows, num_queries, heads, head_size)  # [L, Q, H, d]
        w_k = self.k_weight.view(heads, head_size, embed)  # [H, d, E]
        q_entity = torch.einsum("lqhd,hde->lqhe", q, w_k) / math.sqrt(head_size)  # [L, Q, H, E]
        scores = torch.einsum("lqhe,lke->lqhk", q_entity, entities)  # [L, Q, H, K]
        scores = scores.masked_fill(~visible[:, None, None, :], float("-inf"))
        weights = torch.softmax(scores, dim=-1)  # [L, Q, H, K]
        pooled = torch.einsum("lqhk,lke->lqhe", weights, entities)  # [L, Q, H, E]
        w_v = self.v_proj.weight.view(heads, head_size, embed)  # [H, d, E]
        values = torch.einsum("lqhe,hde->lqhd", pooled, w_v)  # [L, Q, H, d]
        values = values + self.v_proj.bias.view(heads, head_size)
        return self.out_proj(values.reshape(rows, num_queries, embed))


class EntityEncoder(nn.Module):
    """`encode_ff`, `query_ff`, `encode_team_ff`, `encode_opp_ff` and the aggregation.

    forward(own, team, opponents, visible):
        own        # [L, Q, F_own]  one row per query
        team       # [L, K_team, F_team]  (K_team may be 0)
        opponents  # [L, K_opp, F_opp]
        visible    # [L, K_team + K_opp] bool, or None when every entity is seen
        returns    # [L, Q, 2 * embed_size] = concat(encode embedding, context)
    """

    def __init__(self, *, own_size: int, team_size: int, opp_size: int, config: NetworkConfig):
        super().__init__()
        hidden, embed, act = config.hidden_size, config.embed_size, config.activation
        self.kind = config.encoder
        self.embed_size = embed
        self.encode_ff = mlp(own_size, hidden, embed, act)
        self.encode_team_ff = mlp(team_size, hidden, embed, act)
        self.encode_opp_ff = mlp(opp_size, hidden, embed, act)
        self.null_token = nn.Parameter(torch.zeros(embed))  # [E]
        self.query_ff: nn.Module | None = None
        self.attention: EntityAttention | None = None
        self.pool_ff: nn.Module | None = None
        if self.kind == "attention":
            self.query_ff = mlp(embed, hidden, embed, act)
            self.attention = EntityAttention(embed, config.num_heads)
        else:
            self.pool_ff = mlp(2 * embed, hidden, embed, act)

    @property
    def out_size(self) -> int:
        return 2 * self.embed_size

    def forward(
        self,
        own: torch.Tensor,
        team: torch.Tensor,
        opponents: torch.Tensor,
        visible: torch.Tensor | None,
    ) -> torch.Tensor:
        encoded = self.encode_ff(own)  # [L, Q, E]
        num_sets = own.shape[0]
        null = self.null_token.expand(num_sets, 1, self.embed_size)  # [L, 1, E]
        entities = torch.cat(
            [null, self.encode_team_ff(team), self.encode_opp_ff(opponents)], dim=1
        )  # [L, 1 + K, E]
        always = torch.ones(num_sets, 1, dtype=torch.bool, device=own.device)  # [L, 1]
        if visible is None:
            visible = torch.ones(entities.shape[:2], dtype=torch.bool, device=own.device)
        else:
            visible = torch.cat([always, visible], dim=1)  # [L, 1 + K]
        if self.attention is not None and self.query_ff is not None:
            context = self.attention(self.query_ff(encoded), entities, visible)  # [L, Q, E]
        else:
            assert self.pool_ff is not None
            mean, maximum = masked_mean_max(entities, visible)  # [L, E] each
            pooled = self.pool_ff(torch.cat([mean, maximum], dim=-1))  # [L, E]
            context = pooled.unsqueeze(1).expand_as(encoded)
        return torch.cat([encoded, context], dim=-1)
