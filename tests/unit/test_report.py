"""The run report: pictures with the right sizes and colours, and an index.html that links them."""

from types import SimpleNamespace

import imageio.v3 as iio
import numpy as np
import pytest
from PIL import Image

from vmpc.cli.report import main_report
from vmpc.errors import VmpcError
from vmpc.interfaces import Task
from vmpc.planning.episode import TIMING_KEYS, Episode, PlanRecord, episode_metrics, save_episode, timing_summary
from vmpc.planning.pixel_maps import expected_positions
from vmpc.reporting import drawing, report, sections

H = W = 16
T = 2


def hand_made_episode() -> Episode:
    """Two designated pixels (one must stay put), a context frame, 3 executed steps, 3 plans of T=2; each
    object moves 1 cm on the table for every 2 px its pixel moves, and success means within 4 px."""
    rng = np.random.default_rng(0)
    task = Task("hand-made", 11, np.array([[4.0, 4.0], [12.0, 12.0]]), np.array([[4.0, 10.0], [12.0, 12.0]]),
                ["cube", "post"])
    frames = rng.integers(0, 255, size=(5, H, W, 3), dtype=np.uint8)
    true_pixels = np.array([[[4, 4], [12, 12]], [[4, 4], [12, 12]], [[4, 6], [12, 12]], [[4, 8], [12, 13]],
                            [[4, 9], [12, 13]]], dtype=np.float64)
    plans = []
    for k in range(3):
        dists = np.zeros((T, 2, H, W), np.float32)
        dists[:, 0, 4, 5 + k] = dists[:, 1, 12, 12] = 1.0
        plans.append(PlanRecord(step=k, actions=np.full((T, 3), 0.01 * k, np.float32), p0=dists[0],
                                images=frames[k + 1:k + 1 + T].copy() if k < 2 else frames[3:5].copy(),
                                pixel_dists=dists, cost=10.0 - k))
    timing = [dict.fromkeys(TIMING_KEYS, 0.5) for _ in range(3)]
    cube, post = np.zeros((5, 3)), np.zeros((5, 3))  # world positions (m): 0.5 cm per px of their pixel
    cube[:, 1] = 0.005 * (true_pixels[:, 0, 1] - 4)
    post[:, 0] = 0.005 * (true_pixels[:, 1, 1] - 12)
    return Episode(task=task, frames=frames, states=np.zeros((5, 3), np.float32),
                   actions=np.zeros((4, 3), np.float32), first_step=1,
                   objects={"cube": cube, "post": post}, true_pixels=true_pixels, plans=plans, timing=timing,
                   metrics=episode_metrics(task.designated, task.goals, true_pixels[-1], success_px=4.0))


def test_run_report_writes_index_gif_and_plan_strips(tmp_path):
    save_episode(hand_made_episode(), tmp_path)
    index = report.build_run_report(tmp_path)
    page = index.read_text()
    assert index == tmp_path / "index.html"
    for link in ("episode.gif", "distance.png", "plans/plan-00.png", "plans/plan-02.png", "timing.json"):
        assert f"'{link}'" in page and (tmp_path / link).is_file(), link
    assert "<td>final_distance_px</td><td>1.00</td>" in page  # the pixel that must move ended 1 px short
    assert "<td>stationary_improvement_px</td><td>-1.00</td>" in page
    assert "<th>predictor_s</th>" in page  # the timing table
    # The verdict: pixel 0 went from 6 to 1 px of its goal, pixel 1 (keep still) ended 1 px off.
    assert ("<p class='verdict'>The object got 5.0 px closer to its goal, 6.0 → 1.0 px (83 % of the way); "
            "the object to keep still moved at most 1.0 px. A success: the threshold is 4 px (≈ 2.0 cm) from the "
            "goal for the pixels that must move (their mean) and for each pixel that must stay put.</p>") in page
    assert "first actions: dx 1.0 cm, dy 1.0 cm, lift 0; dx 1.0 cm, dy 1.0 cm, lift 0 …" in page  # plan 1

    gif = iio.imread(tmp_path / "episode.gif", index=None)
    assert gif.shape[:3] == (5, 18 + 4 * H, 4 * W)  # every real frame, caption band + 4x upscale
    with Image.open(tmp_path / "episode.gif") as gif_file:
        assert gif_file.info["duration"] == 300
    strip = iio.imread(tmp_path / "plans" / "plan-01.png")
    tile_h, tile_w = 18 + 2 * H, 2 * W
    frames_w = (T + 1) * (tile_w + 3) - 3  # the tiles, then the colour scale beneath (wider: its labels)
    assert strip.shape[0] == 2 * tile_h + 3 + 4 + 30 and strip.shape[1] >= frames_w
    assert (strip[:2 * tile_h + 3, frames_w:] == 255).all()


def test_main_report_rebuilds_and_refuses_other_folders(tmp_path, capsys):
    save_episode(hand_made_episode(), tmp_path)
    assert main_report(SimpleNamespace(run_dir=str(tmp_path))) == 0
    out = capsys.readouterr().out
    assert (tmp_path / "index.html").is_file() and str(tmp_path / "index.html") in out
    assert f"open it in a browser: {(tmp_path / 'index.html').resolve().as_uri()}" in out
    with pytest.raises(VmpcError, match="not a run folder"):
        main_report(SimpleNamespace(run_dir=str(tmp_path / "plans")))


def test_report_names_the_components_and_explains_the_cost(tmp_path):
    save_episode(hand_made_episode(), tmp_path)
    (tmp_path / "recipe.yaml").write_text(
        "vmpc: 1\nenv: {type: sawyer-push}\npredictor: {type: sna, checkpoint: checkpoints/x.pt}\n"
        "cost: {type: expected-distance}\nsampler: {type: hybrid-lift}\n"
        "optimizer: {type: cem, samples: 200, iterations: 3}\n")
    page = report.build_run_report(tmp_path).read_text()
    assert ("env <b>sawyer-push</b> · predictor <b>sna</b> (checkpoint <code>checkpoints/x.pt</code>) · cost "
            "<b>expected-distance</b> · sampler <b>hybrid-lift</b> · optimizer <b>cem</b> (200 samples × 3 "
            "iterations)") in page
    assert "(expected-distance: paper eq. 3: expected Euclidean distance (px)" in page


@pytest.mark.parametrize("content, problem", [
    (b"vmpc: 1\nname: caf\xe9\n", "not UTF-8 text (byte 17)"),  # issue 38, F12
    (b"- a\n- list\n", "a run's recipe must be a mapping of sections (got list)"),
])
def test_report_on_an_unreadable_recipe_is_one_line_and_still_written(tmp_path, content, problem):
    save_episode(hand_made_episode(), tmp_path)
    (tmp_path / "recipe.yaml").write_bytes(content)
    with pytest.raises(VmpcError) as caught:
        main_report(SimpleNamespace(run_dir=str(tmp_path)))
    message = str(caught.value)
    assert message.startswith(f"{tmp_path / 'recipe.yaml'}: {problem} (report written") and "\n" not in message
    assert "<h1>" in (tmp_path / "index.html").read_text()


@pytest.mark.parametrize("pixels, expected", [
    ([(10.0, 10.0, False)], "Nothing moved towards the goal: the object stayed 10.0 px from its goal."),
    ([(10.0, 12.5, False)], "The object ended 2.5 px farther from its goal, 10.0 → 12.5 px."),
    ([(10.0, 4.0, False), (20.0, 2.0, False)],
     "The 2 pushed objects got 12.0 px closer to their goals (mean), 15.0 → 3.0 px (80 % of the way)."),
    ([(0.0, 0.3, True), (0.0, 2.0, True)], "The objects to keep still moved at most 2.0 px."),
])
def test_verdict_says_what_happened(pixels, expected):
    metrics = {"pixels": [{"initial_distance_px": a, "final_distance_px": b, "stationary": still}
                          for a, b, still in pixels]}
    assert sections.verdict(metrics) == expected


def test_actions_read_in_centimetres_and_numbers_have_no_negative_zero():
    assert sections.fmt_action([-0.0447, -0.0344, 2]) == "dx -4.5 cm, dy -3.4 cm, lift 2"
    assert sections.fmt_action([-0.0004, 0.0155, 0.0]) == "dx 0.0 cm, dy 1.6 cm, lift 0"
    assert sections.fmt_action([0.5, 1.0]) == "(0.5, 1)"
    assert sections.num(-0.001) == "0.00" and sections.num(-0.02) == "-0.02"


def test_heat_map_paints_the_mass_in_the_pixel_colour():
    frame = np.full((H, W, 3), 200, np.uint8)
    dists = np.zeros((2, H, W), np.float32)
    dists[0, 3, 5] = 1.0
    dists[1, 10, 2] = dists[1, 10, 3] = 0.5
    out = drawing.overlay_pixel_dists(frame, dists, scale=4)
    assert out.shape == (4 * H, 4 * W, 3)
    np.testing.assert_array_equal(out[3 * 4 + 1, 5 * 4 + 1], drawing.COLORS[0])
    np.testing.assert_array_equal(out[10 * 4 + 2, 2 * 4 + 2], drawing.COLORS[1])
    np.testing.assert_array_equal(out[0, 15 * 4], [80, 80, 80])  # no mass: the frame in dark grey
    np.testing.assert_allclose(expected_positions(dists), [[3.0, 5.0], [10.0, 2.5]])


def test_markers_sit_on_the_block_centre():
    image = drawing.draw_markers(np.zeros((4 * H, 4 * W, 3), np.uint8), 4, goals=[[2, 9]], current=[[12, 3]])
    np.testing.assert_array_equal(image[2 * 4 + 2, 9 * 4 + 2], drawing.COLORS[0])  # cross centre
    np.testing.assert_array_equal(image[12 * 4 + 2, 3 * 4 + 2], drawing.COLORS[0])  # dot
    assert image[8 * 4, 8 * 4].sum() == 0  # nothing drawn elsewhere


@pytest.mark.parametrize(("threads", "said"), [([2, 2], "on 2 torch CPU threads"), ([1], "on 1 torch CPU thread "),
                                               ([2, 1, 2], "on 1-2 torch CPU threads"), (None, "s</b> (building")])
def test_timing_section_says_the_threads_the_plans_ran_on(threads, said):
    assert said in sections.timing_section(timing_summary([dict.fromkeys(TIMING_KEYS, 0.5)] * 3, threads))
