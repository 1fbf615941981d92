"""Talking to a running rcssserver: the process itself (`process`: `RcssServer`, free loopback
ports, synchronous mode), one UDP client (`endpoint`), and every player and the trainer in
lockstep (`clients`: `SyncClients`)."""
