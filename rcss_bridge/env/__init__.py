"""The environments: settings (`config`: `RcssEnvConfig`), one game on its own server
(`game`: `RcssGame`), its PettingZoo view (`parallel`: `RCSSParallelEnv`) and a batch of
games behind football_env's `VectorEnv` contract (`vector`: `RCSSVectorEnv`)."""
