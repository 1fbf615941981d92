"""The server's language: s-expressions (`sexp`), datagrams parsed into typed messages
(`parse`, `messages`, `visual` for `see`, `playmodes`), the flags, goals and lines those
messages name and where they stand (`landmarks`), and the commands players and the trainer
send (`commands`). No numpy here, no sockets."""
