"""Where a player is and what it sees: the player's pose from the flags and lines of the
pitch (`localisation`: `Localiser`), and the ball and players one `see` shows (`see`)."""
