"""Drawing on model frames: nearest-neighbour upscaling, pixel-map overlays, markers, captions, tiling, the
scene picture for choosing pixels, and GIF/PNG writers (used by run reports, scenes and training previews).

Frames are 64x64 uint8 (H, W, 3); everything drawn on them is upscaled by nearest neighbour first, so the
model's pixels stay visible as blocks. Pixel coordinates are (row, col) in the model's resolution; a marker for
pixel (r, c) sits at the centre of that pixel's block. Designated pixel p always has colour COLORS[p].
Markers: goal = cross, start = ring, true current position = dot.
"""

from __future__ import annotations

import numpy as np

# Chosen to stand out from the red arm, the white table and the primary-coloured objects.
COLORS = [(255, 0, 220), (0, 220, 255), (255, 230, 0), (0, 235, 0), (255, 140, 0), (160, 100, 255)]


def color(p: int) -> tuple:
    return COLORS[p % len(COLORS)]


def upscale(frame: np.ndarray, scale: int) -> np.ndarray:
    """(H, W, ...) -> (H*scale, W*scale, ...), nearest neighbour, same dtype."""
    return np.repeat(np.repeat(np.asarray(frame), scale, axis=0), scale, axis=1)


def overlay_pixel_dists(frame: np.ndarray, dists: np.ndarray, scale: int) -> np.ndarray:
    """The upscaled frame in dark grey with each (H, W) map of `dists` (P, H, W) painted in its pixel's colour,
    and a ring at each map's expected position (so a map peaked on one pixel is easy to find); a map with a
    NaN or inf is not painted.

    Each map is normalised by its own maximum (with a square root to keep low mass visible), so a map spread
    over many pixels is as readable as a peaked one; the caption should say so."""
    grey = np.asarray(frame, np.float32).mean(-1, keepdims=True)  # (H, W, 1): colour belongs to the maps
    base = upscale(np.repeat(grey, 3, -1), scale) * 0.4
    for p, dist in enumerate(np.asarray(dists, dtype=np.float32)):
        peak = float(dist.max())
        if not peak > 0 or not np.isfinite(dist).all():  # nothing, or a model's NaN: left grey, no ring
            continue
        alpha = upscale(np.sqrt(dist / peak)[..., None], scale)  # (H*scale, W*scale, 1) in [0, 1]
        base = base * (1 - alpha) + np.asarray(color(p), np.float32) * alpha
    return draw_markers(base.clip(0, 255).astype(np.uint8), scale, starts=expected_pixels(dists))


def expected_pixels(dists: np.ndarray) -> np.ndarray:
    """(P, H, W) maps -> (P, 2) expected (row, col) under each map."""
    dists = np.asarray(dists, np.float64)
    mass = dists.sum(axis=(1, 2)).clip(1e-12)
    rows, cols = np.arange(dists.shape[1]), np.arange(dists.shape[2])
    return np.stack([(dists.sum(2) * rows).sum(1) / mass, (dists.sum(1) * cols).sum(1) / mass], -1)


def _centre(pixel, scale: int) -> tuple[int, int]:  # (row, col) -> cv2 point (x, y) of the block centre
    row, col = pixel
    return int(round((col + 0.5) * scale)), int(round((row + 0.5) * scale))


def draw_markers(image: np.ndarray, scale: int, goals=None, starts=None, current=None) -> np.ndarray:
    """Draw per-pixel markers on an upscaled image (a copy): goals as crosses, starts as rings, current
    true positions as dots; each list is (P, 2) (row, col), None to skip. A black outline keeps every marker
    visible on any background."""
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
                if kind == "goal":
                    cv2.drawMarker(image, centre, col, cv2.MARKER_CROSS, 2 * radius + 1, width)
                elif kind == "start":
                    cv2.circle(image, centre, radius, col, width, lineType=cv2.LINE_AA)
                else:
                    cv2.circle(image, centre, max(2, scale // 2) + (width - 1) // 2, col, -1,
                               lineType=cv2.LINE_AA)
    return image


def caption(image: np.ndarray, text: str, height: int = 18) -> np.ndarray:
    """A white band with `text` above the image."""
    import cv2

    band = np.full((height, image.shape[1], 3), 255, np.uint8)
    cv2.putText(band, text, (3, height - 5), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1, cv2.LINE_AA)
    return np.concatenate([band, image], axis=0)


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
