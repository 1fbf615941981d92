"""The RoboCup 2D soccer server (rcssserver 19) bridge in layers, each using only the ones
above it: one folder per layer, and between `contract/` and `env/` the rcss naive team, whose
players `env/` runs for a scripted side:

| layer                               | modules                                                 |
|-------------------------------------|---------------------------------------------------------|
| `protocol/`: the server's language  | `sexp`, `parse`, `visual`, `messages`, `playmodes`,     |
|                                     | `landmarks`, `commands`                                 |
| `server/`: process and clients      | `process` (`RcssServer`), `endpoint`, `clients`         |
|                                     | (`SyncClients`), `external` (`ExternalTeam`: a RoboCup  |
|                                     | team's start script)                                    |
| `perception/`: where players are    | `localisation` (`Localiser`), `see`                     |
| `contract/`: football_env's terms   | `frames`, `observe`, `actions`, `episode`, `policy_io`  |
| `naive`: the rcss naive team        | `NaivePlayer`                                           |
| `env/`: the environments            | `config` (`RcssEnvConfig`, `RCSS_TEAMS`), `game`        |
|                                     | (`RcssGame`), `parallel` (`RCSSParallelEnv`), `vector`  |
|                                     | (`RCSSVectorEnv`, football_env's `VectorEnv`)           |
| tools                               | `naive_client` (one naive player as a program),         |
|                                     | `measure` (`python -m rcss_bridge.measure`), `fuzzing`  |

Nothing is imported here, so the protocol layer loads without numpy or PettingZoo.
"""
