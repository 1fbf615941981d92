"""The RoboCup 2D soccer server (rcssserver 19) bridge, one folder per layer, each using only
the ones above it:

| layer (folder)                      | modules                                                 |
|-------------------------------------|---------------------------------------------------------|
| `protocol/`: the server's language  | `sexp`, `parse`, `visual`, `messages`, `playmodes`,     |
|                                     | `commands`                                              |
| `server/`: process and clients      | `process` (`RcssServer`), `endpoint`, `clients`         |
|                                     | (`SyncClients`), `external` (`ExternalTeam`: a RoboCup  |
|                                     | team's start script)                                    |
| `perception/`: where players are    | `landmarks`, `localisation` (`Localiser`), `see`        |
| `contract/`: football_env's terms   | `frames`, `observe`, `actions`, `episode`, `policy_io`  |
| `env/`: the environments            | `config` (`RcssEnvConfig`), `game` (`RcssGame`),        |
|                                     | `parallel` (`RCSSParallelEnv`), `vector`                |
|                                     | (`RCSSVectorEnv`, football_env's `VectorEnv`)           |
| tools                               | `naive` (`NaivePlayer`), `naive_client` (one naive      |
|                                     | player as a program), `measure`                         |
|                                     | (`python -m rcss_bridge.measure`), `fuzzing`            |

Nothing is imported here, so the protocol layer loads without numpy or PettingZoo.
"""
