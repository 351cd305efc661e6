"""The run report as a new user reads it in a browser: no picture wider than the page, the episode as a large
filmstrip, the units and the success threshold said, yardsticks where a bench has them."""

import json
import re
import shutil
import subprocess

import numpy as np
import pytest
from PIL import Image
from test_report import H, W, hand_made_episode

from vmpc.planning.episode import save_episode
from vmpc.reporting import drawing, report, sections, yardsticks


def pictures(page: str) -> list[str]:
    return re.findall(r"<img src='([^']+)'", page)


def test_every_picture_fits_the_page_and_the_page_says_its_units(tmp_path):
    save_episode(hand_made_episode(), tmp_path)
    page = report.build_run_report(tmp_path).read_text()
    assert f"max-width:{report.PAGE_PX}px" in page and "img{max-width:100%}" in page
    shown = pictures(page)
    assert {"filmstrip.png", "episode.gif", "distance.png", "plans/plan-00.png"} <= set(shown)
    for name in shown:
        with Image.open(tmp_path / name) as image:
            assert image.width <= report.PAGE_PX, (name, image.width)
    assert page.index("class='verdict'") < page.index("<img")  # the bold line comes first
    assert f"pixels of the {H} × {W} camera image" in page
    assert "1 px ≈ 0.50 cm here" in page  # the hand-made objects move 1 cm per 2 px
    assert "the threshold is 4 px (≈ 2.0 cm)" in page
    assert "Total wall time of the 3 executed steps: <b>6.0 s</b>" in page  # 4 parts x 0.5 s x 3 steps
    assert "3 executed steps, 6.0 s wall time" in page
    assert "overflow-x" not in page  # nothing scrolls sideways


def test_a_long_plan_strip_wraps_to_the_page_instead_of_scrolling():
    run = {"frames": np.zeros((3, 64, 64, 3), np.uint8), "first_step": 0, "goals": np.array([[10.0, 10.0]]),
           "true_pixels": np.zeros((3, 1, 2)), "plan_steps": np.array([0]),
           "plan_images": np.zeros((1, 15, 64, 64, 3), np.uint8),
           "plan_pixel_dists": np.full((1, 15, 1, 64, 64), 1 / 64 ** 2, np.float16),
           "plan_p0": np.zeros((1, 1, 64, 64), np.float16)}
    strip = report.plan_strip(run, 0)
    tile_w = 2 * 64
    per_block = (report.PAGE_PX + 3) // (tile_w + 3)  # 9 tiles of 128 px
    assert strip.shape[1] == per_block * (tile_w + 3) - 3 <= report.PAGE_PX
    blocks = -(-16 // per_block)  # now + 15 predicted steps: 2 blocks of 2 rows, then the colour scale
    assert strip.shape[0] == blocks * (2 * (18 + tile_w) + 3) + (blocks - 1) * 12 + 4 + 30


def test_filmstrip_shows_start_and_end_in_whole_rows_with_the_markers():
    episode = hand_made_episode()
    run = {"frames": np.repeat(episode.frames, 5, axis=0), "first_step": 1,  # 25 frames: 24 planned steps
           "true_pixels": np.repeat(episode.true_pixels, 5, axis=0), "designated": episode.task.designated,
           "goals": episode.task.goals}
    strip = report.filmstrip(run)
    tile = 12 * W  # 192 px tiles of the 16 px frames
    per_row = (report.PAGE_PX + 4) // (tile + 4)
    assert strip.shape == (2 * (18 + tile) + 12, per_row * (tile + 4) - 4, 3)  # 12 frames of 25: two full rows
    start_band, end_band = strip[2, 2], strip[18 + tile + 12 + 2, (per_row - 1) * (tile + 4) + 2]
    np.testing.assert_array_equal(start_band, [200, 240, 200])  # the first tile's caption: START
    np.testing.assert_array_equal(end_band, [255, 230, 170])  # the last one's: END
    goal = episode.task.goals[0]  # the goal's cross in pixel 0's colour at its block centre, first tile
    np.testing.assert_array_equal(strip[18 + int((goal[0] + 0.5) * 12), int((goal[1] + 0.5) * 12)],
                                  drawing.COLORS[0])


def test_distance_plot_and_one_plan_exploitation_gap(tmp_path):
    save_episode(hand_made_episode(), tmp_path)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    metrics["exploitation"] = {"mean_final_pixel_gap_px": 1.5, "mean_executed_pixel_gap_px": 0.5,
                               "mean_cost_gap": -2.0,
                               "per_plan": [{"step": 0, "final_pixel_gap_px": 1.5, "executed_pixel_gap_px": 0.5,
                                             "predicted_cost": 3.0, "true_cost": 5.0}]}
    (tmp_path / "metrics.json").write_text(json.dumps(metrics))
    (tmp_path / "exploitation.png").write_bytes(b"left by an older report")
    page = report.build_run_report(tmp_path).read_text()
    assert "exploitation.png" not in page and not (tmp_path / "exploitation.png").exists()
    assert "<td>0</td><td>1.50</td><td>0.50</td><td>3.00</td><td>5.00</td>" in page  # its numbers, as a table
    assert "dotted lines where the planner planned again" in page


def test_checkpoint_is_shown_relative_to_its_repository(tmp_path):
    (tmp_path / "repo" / ".git").mkdir(parents=True)
    checkpoint = tmp_path / "repo" / "checkpoints" / "sna.pt"
    assert sections.shown_path(checkpoint) == "checkpoints/sna.pt"
    assert sections.shown_path("checkpoints/sna.pt") == "checkpoints/sna.pt"
    recipe = {"predictor": {"type": "sna", "checkpoint": str(checkpoint)}}
    assert "(checkpoint <code>checkpoints/sna.pt</code>)" in sections.recipe_summary(recipe)


def test_scale_needs_a_moved_object_and_finds_the_one_under_the_pixel():
    run = {"true_pixels": np.array([[[0.0, 0.0]], [[0.0, 4.0]], [[3.0, 4.0]]]),  # a 4 px, then a 3 px move
           "object/still": np.zeros((3, 3)),
           "object/cube": np.array([[0.0, 0.0, 0.8], [0.0, 0.04, 0.8], [0.03, 0.04, 0.8]]),  # 4 cm, then 3 cm
           "object/other": np.array([[0.0, 0.0, 0.8], [0.0, 0.0, 0.8], [0.5, 0.0, 0.8]])}
    assert abs(yardsticks.cm_per_px(run) - 1.0) < 1e-9
    run["true_pixels"] = np.zeros((3, 1, 2))
    assert yardsticks.cm_per_px(run) is None
    page = sections.units_paragraph({"frames": np.zeros((1, 48, 80, 3)), "actions": np.zeros((0, 3)),
                                     "first_step": 0}, None)
    assert "48 × 80 camera image" in page and "no scale in cm" in page


def test_a_bench_episode_shows_the_other_methods_on_the_same_task(tmp_path):
    out = tmp_path / "bench"
    media = out / "media" / "sna" / "003"
    media.mkdir(parents=True)
    save_episode(hand_made_episode(), media)
    for method, policy, final, success in (("random", "random", 12.0, False), ("oracle", "plan", 0.5, True),
                                           ("sna", "plan", 1.0, True)):
        (out / "episodes" / method).mkdir(parents=True)
        (out / "episodes" / method / "003.json").write_text(json.dumps(
            {"method": method, "policy": policy,
             "metrics": {"final_distance_px": final, "success": success, "success_px": 4.0}}))
    (out / "episodes" / "random" / "004.json").write_text("{}")  # another task: not shown
    page = report.build_run_report(media).read_text()
    assert "<h2>Against the other methods</h2>" in page
    assert "<td>random</td><td>random</td><td>12.0 (≈ 6.0 cm)</td><td>no</td>" in page
    assert "<td>oracle</td><td>plan</td><td>0.5 (≈ 0.2 cm)</td><td>yes</td>" in page
    assert "<td>sna (this run)</td>" in page
    assert yardsticks.bench_neighbours(tmp_path) == []


def test_shared_colour_scale_is_logarithmic_from_the_peak():
    frame = np.zeros((H, W, 3), np.uint8)
    dists = np.zeros((1, H, W), np.float32)
    dists[0, 2, 2], dists[0, 5, 5], dists[0, 8, 8] = 0.1, 0.001, 0.01  # peak, peak / 100, peak / 10
    out = drawing.overlay_pixel_dists(frame, dists, 1, peak=0.1, ring=False)
    np.testing.assert_array_equal(out[2, 2], drawing.COLORS[0])  # full colour at the peak
    assert out[5, 5].sum() < out[8, 8].sum() < out[2, 2].sum()  # a decade less, a third of the colour less
    np.testing.assert_allclose(out[8, 8], np.asarray(drawing.COLORS[0]) * 2 / 3, atol=1)
    assert out[0, 0].sum() == 0  # no mass: the (black) frame
    bar = drawing.colour_bar(600, 0.1, 2)
    assert bar.shape == (30, 600, 3) and (bar == drawing.COLORS[1]).all(-1).any()  # one gradient per pixel


def test_in_a_real_browser_the_page_does_not_scroll_sideways(tmp_path):
    """Headless Chromium draws the page in a 1280 px window: nothing is painted right of the centred page."""
    browser = next((shutil.which(b) for b in ("chromium", "chromium-browser", "google-chrome") if shutil.which(b)),
                   None)
    if browser is None:
        pytest.skip("no headless Chromium installed (apt-get install chromium); the structural tests above "
                    "check the same widths without one")
    save_episode(hand_made_episode(), tmp_path)
    index = report.build_run_report(tmp_path)
    shot = tmp_path / "screenshot.png"
    subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                    "--window-size=1280,2000", f"--screenshot={shot}", index.as_uri()],
                   check=True, capture_output=True, timeout=60)
    image = np.asarray(Image.open(shot).convert("RGB"))
    assert image.shape[1] == 1280
    right_edge = (1280 + report.PAGE_PX) // 2 + 16  # the page is centred, with 1 em of padding
    assert (image[:, right_edge:] == 255).all()
    assert (image[:, :right_edge] != 255).any()  # the page was drawn at all
