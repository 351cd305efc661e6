"""Drawing on model frames: nearest-neighbour upscaling, pixel-map overlays, markers, captions, tiling, the
scene picture for choosing pixels, and GIF/PNG writers (used by run reports, scenes and training previews).

Frames are 64x64 uint8 (H, W, 3); everything drawn on them is upscaled by nearest neighbour first, so the
model's pixels stay visible as blocks. Pixel coordinates are (row, col) in the model's resolution; a marker for
pixel (r, c) sits at the centre of that pixel's block. Designated pixel p always has colour COLORS[p].
Markers: goal = cross, start = ring, true current position = dot.
"""

from __future__ import annotations

import numpy as np

from vmpc.planning.pixel_maps import expected_positions

# Chosen to stand out from the red arm, the white table and the primary-coloured objects.
COLORS = [(255, 0, 220), (0, 220, 255), (255, 230, 0), (0, 235, 0), (255, 140, 0), (160, 100, 255)]


def color(p: int) -> tuple:
    return COLORS[p % len(COLORS)]


def upscale(frame: np.ndarray, scale: int) -> np.ndarray:
    """(H, W, ...) -> (H*scale, W*scale, ...), nearest neighbour, same dtype."""
    return np.repeat(np.repeat(np.asarray(frame), scale, axis=0), scale, axis=1)


def overlay_pixel_dists(frame: np.ndarray, dists: np.ndarray, scale: int, peak: float | None = None,
                        ring: bool = True) -> np.ndarray:
    """The upscaled frame in dark grey with each (H, W) map of `dists` (P, H, W) painted in its pixel's colour,
    and with `ring` a ring at each map's expected position (so a map peaked on one pixel is easy to find in a
    small picture); a map with a NaN or inf is not painted.

    Without `peak` each map is normalised by its own maximum, with a square root to keep low mass visible, so a
    spread map is as readable as a peaked one (the caption should say so). With a `peak` shared by several
    pictures the colour is on a log scale from peak / 10**SCALE_DECADES (nothing) to peak (full colour), one
    scale that colour_bar draws and that shows a spread map beside a peaked one."""
    grey = np.asarray(frame, np.float32).mean(-1, keepdims=True)  # (H, W, 1): colour belongs to the maps
    base = upscale(np.repeat(grey, 3, -1), scale) * 0.4
    for p, dist in enumerate(np.asarray(dists, dtype=np.float32)):
        top = float(dist.max()) if peak is None else float(peak)
        if not top > 0 or not np.isfinite(dist).all():  # nothing, or a model's NaN: left grey, no ring
            continue
        if peak is None:
            strength = np.sqrt(dist / top)
        else:
            strength = (np.log10(np.maximum(dist, 1e-30) / top) / SCALE_DECADES + 1).clip(0, 1)
        alpha = upscale(strength[..., None], scale)  # (H*scale, W*scale, 1) in [0, 1]
        base = base * (1 - alpha) + np.asarray(color(p), np.float32) * alpha
    image = base.clip(0, 255).astype(np.uint8)
    return draw_markers(image, scale, starts=expected_positions(dists)) if ring else image


SCALE_DECADES = 3  # a shared colour scale spans probabilities from its peak down to a thousandth of it


def colour_bar(width: int, peak: float, pixels: int, height: int = 14) -> np.ndarray:
    """The scale of overlay_pixel_dists(..., peak=peak) as a white band `width` wide (or as wide as its labels
    need): for each of `pixels`
    designated pixels a gradient from the empty dark grey to its colour, the probability written at each
    decade."""
    import cv2

    label_w = 210
    bar_w = max(60, (width - label_w) // max(1, pixels) - 40)
    width = max(width, label_w + pixels * (bar_w + 40))  # wider than asked rather than cut off
    band = np.full((height + 16, width, 3), 255, np.uint8)
    cv2.putText(band, "probability per pixel (log):", (3, height - 2), cv2.FONT_HERSHEY_SIMPLEX, 0.42,
                (0, 0, 0), 1, cv2.LINE_AA)
    ramp = np.linspace(0.0, 1.0, bar_w, dtype=np.float32)[None, :, None]  # (1, bar_w, 1): alpha, as painted
    grey = np.full(3, 80.0, np.float32)  # what an empty pixel of a mid-grey frame looks like
    for p in range(pixels):
        left = label_w + p * (bar_w + 40)
        band[:height, left:left + bar_w] = grey * (1 - ramp) + np.asarray(color(p), np.float32) * ramp
        for decade in range(SCALE_DECADES + 1):
            x = left + round(decade / SCALE_DECADES * (bar_w - 1))
            text = f"{peak * 10.0 ** (decade - SCALE_DECADES):.2g}"
            cv2.putText(band, text, (max(0, min(x - 10, width - 40)), height + 13), cv2.FONT_HERSHEY_SIMPLEX,
                        0.36, (0, 0, 0), 1, cv2.LINE_AA)
    return band


def _centre(pixel, scale: int) -> tuple[int, int]:  # (row, col) -> cv2 point (x, y) of the block centre
    row, col = pixel
    return int(round((col + 0.5) * scale)), int(round((row + 0.5) * scale))


def draw_markers(image: np.ndarray, scale: int, goals=None, starts=None, current=None,
                 open_goals: bool = False) -> np.ndarray:
    """Draw per-pixel markers on an upscaled image (a copy): goals as crosses, starts as rings, current
    true positions as dots; each list is (P, 2) (row, col), None to skip. A black outline keeps every marker
    visible on any background. With `open_goals` a goal cross has no centre and longer arms, so what is
    painted on the goal pixel and around it (a pixel map) stays visible."""
    import cv2

    image = np.ascontiguousarray(image).copy()
    radius = max(3, round(1.5 * scale))
    for pixels, kind in ((starts, "start"), (goals, "goal"), (current, "current")):
        if pixels is None:
            continue
        for p, pixel in enumerate(np.asarray(pixels, dtype=np.float64)):
            if not np.isfinite(pixel).all():  # the expected position under a NaN map is nowhere
                continue
            centre = _centre(pixel, scale)
            for col, width in (((0, 0, 0), 3), (color(p), 1)):  # outline first, then the colour on top
                if kind == "goal" and open_goals:
                    gap = 2 * scale + 1
                    for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                        cv2.line(image, (centre[0] + dx * gap, centre[1] + dy * gap),
                                 (centre[0] + dx * (gap + radius), centre[1] + dy * (gap + radius)), col, width)
                elif kind == "goal":
                    cv2.drawMarker(image, centre, col, cv2.MARKER_CROSS, 2 * radius + 1, width)
                elif kind == "start":
                    cv2.circle(image, centre, radius, col, width, lineType=cv2.LINE_AA)
                else:
                    cv2.circle(image, centre, max(2, scale // 2) + (width - 1) // 2, col, -1,
                               lineType=cv2.LINE_AA)
    return image


def caption(image: np.ndarray, text: str, height: int = 18, background=(255, 255, 255)) -> np.ndarray:
    """A band (white unless `background` says) with `text` above the image."""
    import cv2

    band = np.full((height, image.shape[1], 3), background, np.uint8)
    cv2.putText(band, text, (3, height - 5), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1, cv2.LINE_AA)
    return np.concatenate([band, image], axis=0)


def wrap(rows: list[list[np.ndarray]], max_width: int, gap: int = 3, block_gap: int = 12) -> np.ndarray:
    """grid(rows), its columns cut into blocks of as many as fit in `max_width` px, the blocks stacked top to
    bottom (so a long strip reads like lines of text instead of scrolling sideways)."""
    w = rows[0][0].shape[1]
    per_block = max(1, (max_width + gap) // (w + gap))
    length = max(len(r) for r in rows)
    blocks = [grid([r[start:start + per_block] for r in rows if r[start:start + per_block]], gap)
              for start in range(0, length, per_block)]
    return column(blocks, block_gap)


def column(images: list[np.ndarray], gap: int) -> np.ndarray:
    """Images one under the other, `gap` white px between them, left-aligned on a white band as wide as the
    widest."""
    width = max(image.shape[1] for image in images)
    out = []
    for image in images:
        padded = np.full((image.shape[0], width, 3), 255, np.uint8)
        padded[:, :image.shape[1]] = image
        out += [padded, np.full((gap, width, 3), 255, np.uint8)]
    return np.concatenate(out[:-1], axis=0)


def grid(rows: list[list[np.ndarray]], gap: int = 3) -> np.ndarray:
    """Tile equally sized images into rows with white gaps."""
    h, w = rows[0][0].shape[:2]
    width = max(len(r) for r in rows)
    out = np.full((len(rows) * (h + gap) - gap, width * (w + gap) - gap, 3), 255, np.uint8)
    for i, row in enumerate(rows):
        for j, tile in enumerate(row):
            out[i * (h + gap):i * (h + gap) + h, j * (w + gap):j * (w + gap) + w] = tile
    return out


def scene_picture(image: np.ndarray, objects: dict, scale: int = 8, step: int = 8, designated=None,
                  goals=None, outline=None) -> np.ndarray:
    """A scene's first image for choosing pixels: upscaled, a grid line every `step` px with its row / column
    number in the margins, each object's pixel (`objects`: name -> (row, col, visible) or None) as a ring with
    its name, a task's designated pixels (rings) and goals (crosses) when given, and `outline` (K, 2), the
    (row, col) polygon where goals may be, as a dashed line."""
    import cv2

    h, w = image.shape[:2]
    big = upscale(image, scale).astype(np.float32)
    for k in range(0, max(h, w) + 1, step):  # the grid, dark over light and light over dark
        for lines in (big[min(k * scale, h * scale - 1), :], big[:, min(k * scale, w * scale - 1)]):
            dark = lines.mean(-1, keepdims=True) < 110
            lines[...] = 0.4 * lines + 0.6 * np.where(dark, 255.0, 0.0)
    big = big.clip(0, 255).astype(np.uint8)
    if outline is not None:  # dashes of black and orange: visible on the table, the arm and the grid
        corners = np.asarray(outline, np.float64)
        for a, b in zip(corners, np.roll(corners, -1, axis=0), strict=True):
            pieces = max(2, int(np.linalg.norm(b - a) * scale / 6))
            for k, (p, q) in enumerate(zip(np.linspace(0, 1, pieces)[:-1], np.linspace(0, 1, pieces)[1:],
                                           strict=True)):
                ends = [_centre(a + t * (b - a), scale) for t in (p, q)]
                cv2.line(big, *ends, (0, 0, 0) if k % 2 else (255, 120, 0), 2, lineType=cv2.LINE_AA)
    big = draw_markers(big, scale, starts=designated, goals=goals)
    for name, pixel in ((n, q) for n, q in objects.items() if q is not None):
        centre = _centre(pixel[:2], scale)
        ring = (255, 255, 255) if pixel[2] > 0 else (128, 128, 128)
        cv2.circle(big, centre, scale, (0, 0, 0), 3, lineType=cv2.LINE_AA)
        cv2.circle(big, centre, scale, ring, 1, lineType=cv2.LINE_AA)
        label = f"{name} ({pixel[0]:.0f}, {pixel[1]:.0f})" + ("" if pixel[2] > 0 else " hidden")
        origin = (centre[0] + scale + 2, centre[1] + 4)
        for col, width in (((0, 0, 0), 3), ((255, 255, 255), 1)):
            cv2.putText(big, label, origin, cv2.FONT_HERSHEY_SIMPLEX, 0.45, col, width, cv2.LINE_AA)
    margin = 28
    out = np.full((h * scale + margin, w * scale + margin, 3), 255, np.uint8)
    out[margin:, margin:] = big
    for k in range(0, max(h, w), step):
        if k < w:  # column numbers along the top
            cv2.putText(out, str(k), (margin + k * scale + 2, margin - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                        (0, 0, 0), 1, cv2.LINE_AA)
        if k < h:  # row numbers down the left
            cv2.putText(out, str(k), (2, margin + k * scale + 12), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1,
                        cv2.LINE_AA)
    return out


def write_gif(path, frames: list[np.ndarray], seconds_per_frame: float = 0.3) -> None:
    import imageio.v3 as iio

    # Pillow's GIF writer takes the frame duration in milliseconds.
    iio.imwrite(path, np.stack(frames), extension=".gif", duration=int(seconds_per_frame * 1000), loop=0)


def write_png(path, image: np.ndarray) -> None:
    import imageio.v3 as iio

    iio.imwrite(path, image, extension=".png")
