"""Where a player is and what it sees: the flags and lines of the pitch (`landmarks`), the
player's pose from them (`localisation`: `Localiser`), and the ball and players one `see`
shows (`see`)."""
