"""The RoboCup 2D soccer server (rcssserver 19) bridge, in layers:

| layer                   | modules                                                         |
|-------------------------|-----------------------------------------------------------------|
| protocol                | `sexp`, `protocol`, `visual`, `messages`, `playmodes`, `commands` |
| server and clients      | `server` (`RcssServer`), `endpoint`, `clients` (`SyncClients`)  |
| where players are       | `landmarks`, `localisation` (`Localiser`), `perception`         |
| football_env's contract | `frames`, `observe`, `actions`, `episode`, `policy_io`          |
| environments            | `config` (`RcssEnvConfig`), `game` (`RcssGame`),                |
|                         | `env` (`RCSSParallelEnv`), `vector_env` (`RCSSVectorEnv`)       |
| tools                   | `naive` (`NaivePlayer`), `measure` (`python -m rcss_bridge.measure`) |

Nothing is imported here, so the protocol layer loads without numpy or PettingZoo.
"""
