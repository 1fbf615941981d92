# Full 11 vs 11 at the kick-off spots of its formation: EnvParams' defaults (football_env.params;
# every field is a key, e.g. env.kick_speed).
defaults:
  - /schema/env@_here_
  - _self_

