"""The HTML replay viewer: the embedded data, a self-contained page, and (with a Chromium on
PATH) what the page draws, read back from headless screenshots and the DOM."""

from __future__ import annotations

import html.parser
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from football_env.params import AWAY, HOME, EnvParams
from football_env.replay.recording import MatchRecording, record_match
from football_env.replay.render import (
    AWAY_COLOUR,
    BALL_COLOUR,
    GRASS_COLOUR,
    HOME_COLOUR,
    STRIPE_COLOUR,
)
from football_env.replay.viewer import (
    CANVAS_ID,
    DATA_ID,
    HEADING_SCALE,
    POSITION_SCALE,
    SCORE_ID,
    STEP_ID,
    canvas_pixel,
    hex_colour,
    main,
    viewer_data,
    viewer_html,
    write_viewer,
)
from football_env.teams import make_team

PARAMS = EnvParams(team_sizes=(1, 1), episode_length=10)
SCALE = 8  # the pages are opened with #scale=8: the canvas is render's 880 x 672 frame
WINDOW = (880, 860)  # the viewport is about 87 px shorter than the window in headless mode
CHROMIUM = shutil.which("chromium")


def three_frames(names: tuple[str, str] = ("blue", "red")) -> MatchRecording:
    """Home walks 10 units right, then scores; away stands still; the ball drifts right.

    Home faces up (heading pi/2), so its legs lie along x and its facing line points up.
    """
    return MatchRecording(
        PARAMS,
        pos=[
            [(-25.0, 10.0), (25.0, -10.0)],
            [(-15.0, 10.0), (25.0, -10.0)],
            [(-15.0, 10.0), (25.0, -10.0)],
        ],
        heading=[[np.pi / 2, -np.pi / 2]] * 3,
        ball_pos=[(0.0, 25.0), (5.0, 25.0), (10.0, 25.0)],
        score=[(0, 0), (0, 0), (1, 0)],
        team_names=names,
    )


class _DataScript(html.parser.HTMLParser):
    """Collects the text of the element with id `DATA_ID`."""

    def __init__(self) -> None:
        super().__init__()
        self.inside, self.text = False, ""

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.inside = ("id", DATA_ID) in attrs

    def handle_data(self, data: str) -> None:
        if self.inside:
            self.text += data

    def handle_endtag(self, tag: str) -> None:
        self.inside = False


def embedded_data(page: str) -> dict:
    parser = _DataScript()
    parser.feed(page)
    return json.loads(parser.text)


def test_the_data_decodes_to_the_recording_within_rounding() -> None:
    params = EnvParams(team_sizes=(2, 3), episode_length=40)
    home, away = make_team("naive", params, HOME), make_team("random", params, AWAY, seed=1)
    recording = record_match(params, home, away, seed=2)
    data = viewer_data(recording, fps=10)
    assert (data["frames"], data["team_sizes"], data["fps"]) == (41, [2, 3], 10)
    pos = np.reshape(data["pos"], (41, 5, 2)) / POSITION_SCALE
    heading = np.reshape(data["heading"], (41, 5)) / HEADING_SCALE
    ball = np.reshape(data["ball"], (41, 2)) / POSITION_SCALE
    # Rounded to 0.01 units (0.08 px at scale 8) and 0.001 rad.
    np.testing.assert_allclose(pos, recording.pos, atol=0.005 + 1e-9)
    np.testing.assert_allclose(heading, recording.heading, atol=0.0005 + 1e-9)
    np.testing.assert_allclose(ball, recording.ball_pos, atol=0.005 + 1e-9)
    assert np.reshape(data["score"], (41, 2)).tolist() == recording.score.tolist()
    assert data["goals"] == [list(goal) for goal in recording.goals]
    assert data["colours"]["teams"] == ["#286eeb", "#e12d2d"]  # render's (40, 110, 235) etc.


def test_the_page_is_self_contained_and_embeds_the_data() -> None:
    recording = three_frames(names=("</script><b>home", "away & co"))
    page = viewer_html(recording)
    assert embedded_data(page) == viewer_data(recording)
    assert "http://" not in page
    assert "https://" not in page
    assert not re.search(r"<(link|img|iframe)\b|\bsrc=|@import|url\(", page)
    # A name cannot close the data's <script>; the title is escaped.
    assert page.count("</script>") == 2
    assert "<title>&lt;/script&gt;&lt;b&gt;home 1 - 0 away &amp; co · replay</title>" in page
    for element in (CANVAS_ID, SCORE_ID, STEP_ID):
        assert f'id="{element}"' in page


def test_hex_colour() -> None:
    # 40 = 0x28, 110 = 0x6e, 235 = 0xeb.
    assert hex_colour((40, 110, 235)) == "#286eeb"
    assert hex_colour((0, 5, 255)) == "#0005ff"


def test_cli_writes_the_page_of_a_saved_recording(tmp_path, capsys) -> None:
    saved = three_frames().save(tmp_path / "match.npz")
    assert main([str(saved)]) == 0
    assert "match.html (3 frames, blue 1 - 0 red · replay)" in capsys.readouterr().out
    assert embedded_data((tmp_path / "match.html").read_text()) == viewer_data(three_frames())
    (tmp_path / "bad.npz").write_bytes(b"not a recording")
    with pytest.raises(SystemExit) as exc:
        main([str(tmp_path / "bad.npz"), str(tmp_path / "bad.html")])
    assert exc.value.code == 2
    assert "bad.npz is not a match recording" in capsys.readouterr().err
    assert not (tmp_path / "bad.html").exists()
    with pytest.raises(SystemExit):
        main([str(saved), str(tmp_path / "page.htm")])


def test_module_entry_point_runs(tmp_path) -> None:
    saved = three_frames().save(tmp_path / "m.npz")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "football_env.replay.viewer",
            str(saved),
            str(tmp_path / "out" / "m.html"),
        ],
        check=True,
        capture_output=True,
        timeout=120,
    )
    assert (tmp_path / "out" / "m.html").stat().st_size > 0


# -- in a browser ------------------------------------------------------------------------


def chromium(*flags: str, url: str, tmp_path: Path) -> str:
    if CHROMIUM is None:
        pytest.skip("no `chromium` on PATH (Debian: apt-get install chromium)")
    done = subprocess.run(
        [
            CHROMIUM,
            "--headless",
            "--no-sandbox",  # the tests may run as root
            "--disable-gpu",
            "--hide-scrollbars",
            "--force-device-scale-factor=1",
            f"--user-data-dir={tmp_path / 'profile'}",
            f"--window-size={WINDOW[0]},{WINDOW[1]}",
            "--virtual-time-budget=2000",  # let the page's script run first
            *flags,
            url,
        ],
        capture_output=True,
        text=True,
        timeout=90,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


@pytest.fixture(scope="module")
def page(tmp_path_factory) -> Path:
    return write_viewer(three_frames(), tmp_path_factory.mktemp("viewer") / "match.html")


def url(page: Path, step: int) -> str:
    return f"{page.resolve().as_uri()}#step={step}&scale={SCALE}"


def screenshot(page: Path, step: int, tmp_path: Path) -> np.ndarray:
    """The page at `step` as RGB [H, W, 3]."""
    path = tmp_path / f"step{step}.png"
    chromium(f"--screenshot={path}", url=url(page, step), tmp_path=tmp_path)
    return np.asarray(Image.open(path).convert("RGB"))


def dom(page: Path, step: int, tmp_path: Path) -> str:
    return chromium("--dump-dom", url=url(page, step), tmp_path=tmp_path)


def text_of(element_id: str, document: str) -> str:
    match = re.search(rf'id="{element_id}"[^>]*>([^<]*)<', document)
    assert match is not None, document[:2000]
    return match.group(1)


def colour_at(image: np.ndarray, world: tuple[float, float], origin: tuple[float, float]):
    col, row = np.floor(canvas_pixel(np.array(world), params=PARAMS, scale=SCALE) + origin)
    return tuple(int(v) for v in image[int(row), int(col)])


def test_the_page_opens_paused_at_the_step_with_its_score(page, tmp_path) -> None:
    first, last = dom(page, 0, tmp_path), dom(page, 2, tmp_path)
    assert text_of(SCORE_ID, first) == "0 - 0"
    assert text_of(STEP_ID, first) == "step 0/10"
    assert text_of(SCORE_ID, last) == "1 - 0"  # home scored in the step to frame 2
    assert text_of(STEP_ID, last) == "step 2/10"
    assert text_of("home-name", last) == "blue"
    assert re.search(r'<body data-frame="2" data-playing="0"', last)
    canvas = re.search(rf'<canvas id="{CANVAS_ID}"[^>]*>', last)
    assert canvas is not None
    assert 'data-scale="8"' in canvas.group(0)
    assert 'width="880" height="672"' in canvas.group(0)  # render.frame_size at scale 8
    # Out-of-range steps are clamped to the recording.
    assert re.search(r'<body data-frame="2"', dom(page, 99, tmp_path))


def test_players_and_ball_are_drawn_where_the_mapping_says(page, tmp_path) -> None:
    document = dom(page, 0, tmp_path)
    left, top = (
        float(re.search(rf'data-{side}="([-\d.]+)"', document).group(1)) for side in ("left", "top")
    )
    origin = (left, top)
    image = screenshot(page, 0, tmp_path)
    # Inside the home disc, below its centre (the facing line points up, the number sits in
    # the middle), and on its legs 2 units to either side: home blue.
    assert colour_at(image, (-25.0, 9.3), origin) == HOME_COLOUR
    assert colour_at(image, (-27.0, 10.0), origin) == HOME_COLOUR
    assert colour_at(image, (-23.0, 10.0), origin) == HOME_COLOUR
    # The away player faces down: above its centre is red.
    assert colour_at(image, (25.0, -9.3), origin) == AWAY_COLOUR
    assert colour_at(image, (0.0, 25.0), origin) == BALL_COLOUR
    # Stepping moves the home player 10 units right: its old spot is bare grass, the new one
    # blue (the stripes alternate every 10 units from x = -50: -25 is grass, -15 a stripe).
    moved = screenshot(page, 1, tmp_path)
    assert colour_at(moved, (-25.0, 9.3), origin) == GRASS_COLOUR
    assert colour_at(moved, (-15.0, 9.3), origin) == HOME_COLOUR
    assert colour_at(image, (-15.0, 9.3), origin) == STRIPE_COLOUR
    assert colour_at(moved, (5.0, 25.0), origin) == BALL_COLOUR


def test_playing_runs_to_the_end_and_stops(page, tmp_path) -> None:
    # Opened at frame 0 playing: the 2 remaining frames take 0.1 s of the 2 s of page time.
    document = chromium("--dump-dom", url=url(page, 0) + "&paused=0", tmp_path=tmp_path)
    assert re.search(r'<body data-frame="2" data-playing="0"', document)
    assert text_of(SCORE_ID, document) == "1 - 0"
