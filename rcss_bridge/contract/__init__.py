"""football_env's contract on the server: frames and units (`frames`), observations built
from what players are told (`observe`), `[move, rotate]` and hybrid actions as commands
(`actions`), episodes run by the trainer (`episode`), and what passes between a policy and
the players in one cycle (`policy_io`)."""
