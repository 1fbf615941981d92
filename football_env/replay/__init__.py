"""Watching games: drawing, recording, the replay page and the match command.

| module          | what it holds                                                          |
|-----------------|------------------------------------------------------------------------|
| `render`        | `render_frame`, `match_frames`, `render_recording`, `write_video`      |
| `recording`     | `MatchRecording` (a whole game, saved as `.npz`), `record_match`       |
| `viewer`        | `write_viewer`: a self-contained HTML replay page of a recording       |
| `viewer_assets` | the page's script and style                                            |
| `play`          | `python -m football_env.replay.play`: two teams, a score table, videos |

The simulator (`football_env.core`) does not depend on anything here.
"""
