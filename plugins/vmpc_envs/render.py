"""A fast fixed-camera renderer and its pinhole projection, on a robosuite env's MjModel / MjData.

robosuite's camera observation costs 120-140 ms per 64x64 frame here; a bare `mujoco.Renderer` without
multisampling, shadows, reflections and skybox takes ~20 ms, so the env renders with this instead.
mujoco is imported inside the class, so importing this module stays light.
"""

from __future__ import annotations

import atexit
import os

import numpy as np

_CULLED_GROUP = 5  # robosuite draws groups 0 (collision) and 1 (visual) only


class FixedCameraRenderer:
    """Renders one named camera to (H, W, 3) uint8 with row 0 at the top, and projects world points onto it."""

    def __init__(self, model, data, camera: str, image_size: int):
        os.environ.setdefault("MUJOCO_GL", "egl")
        import mujoco

        self._mujoco = mujoco
        self.model, self.data, self.image_size = model, data, image_size
        self.camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if self.camera_id < 0:
            raise ValueError(f"camera '{camera}' is not in the model")
        model.vis.quality.offsamples = 0  # multisampling dominates the cost of a tiny frame
        self.renderer = mujoco.Renderer(model, image_size, image_size)
        # Free the GL context at exit before mujoco's own exit hook (registered by the first context, so
        # it runs after this one) terminates the EGL display; otherwise the renderer's __del__ raises.
        atexit.register(self.renderer.close)
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION,
                     mujoco.mjtRndFlag.mjRND_SKYBOX):
            self.renderer.scene.flags[flag] = 0
        self.options = mujoco.MjvOption()
        self.options.geomgroup[0] = 0  # group 0 holds robosuite's collision meshes: draw visual meshes only
        self.options.geomgroup[_CULLED_GROUP] = 0
        self.cull = True  # skip geoms outside the view frustum (False: draw everything, same picture)
        self._groups = model.geom_group.copy()
        self._cullable = model.geom_rbound > 0  # rbound 0: planes, unbounded
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])  # (8, 3)
        aabb = model.geom_aabb  # (ngeom, 6): box centre and half sizes in the geom frame
        self._box_corners = aabb[:, None, :3] + signs[None] * aabb[:, None, 3:]  # (ngeom, 8, 3)
        half_fov = np.deg2rad(model.cam_fovy[self.camera_id]) / 2
        self._cos_sin = np.cos(half_fov), np.sin(half_fov)

    def render(self) -> np.ndarray:  # (H, W, 3) uint8, row 0 = top
        # mujoco.Renderer already flips OpenGL's bottom-up rows (robosuite's own renderer does not).
        self._update_scene()
        return self.renderer.render()

    def _update_scene(self) -> None:
        # The Sawyer's meshes have ~290k triangles and software GL pays per triangle, not per pixel; geoms
        # whose bounding box lies outside the view frustum (base, shoulder, head, ...) cannot show, so move
        # them to a hidden group for this frame. The picture is unchanged (a test compares).
        corners = self.data.geom_xpos[:, None, :] + np.einsum(
            "gij,gkj->gki", self.data.geom_xmat.reshape(-1, 3, 3), self._box_corners)  # (ngeom, 8, 3) world
        local = (corners - self.data.cam_xpos[self.camera_id]) @ self.data.cam_xmat[self.camera_id].reshape(3, 3)
        depth = -local[..., 2]  # (ngeom, 8)
        cos_a, sin_a = self._cos_sin
        outside = np.zeros(len(corners), dtype=bool)
        for lateral in (local[..., 0], -local[..., 0], local[..., 1], -local[..., 1]):
            outside |= np.all(lateral * cos_a - depth * sin_a > 0, axis=1)  # every corner beyond one side
        outside |= np.all(depth < 0, axis=1)
        culled = outside & self._cullable if self.cull else np.zeros_like(outside)
        self.model.geom_group[:] = np.where(culled, _CULLED_GROUP, self._groups)
        self.renderer.update_scene(self.data, camera=self.camera_id, scene_option=self.options)

    def segment(self) -> np.ndarray:  # (H, W) int: MuJoCo geom id per pixel, -1 for background
        self.renderer.enable_segmentation_rendering()
        try:
            self._update_scene()
            ids, types = np.moveaxis(self.renderer.render(), -1, 0)  # (2, H, W): object id and type
        finally:
            self.renderer.disable_segmentation_rendering()
        return np.where(types == self._mujoco.mjtObj.mjOBJ_GEOM, ids, -1)

    def project(self, world_xyz) -> np.ndarray:
        """(..., 3) world points -> (..., 2) float (row, col); pixel (r, c) covers [r - .5, r + .5)."""
        points = np.asarray(world_xyz, dtype=float)
        cam_pos = self.data.cam_xpos[self.camera_id]
        cam_rot = self.data.cam_xmat[self.camera_id].reshape(3, 3)  # columns: camera x, y, z in world
        local = (points - cam_pos) @ cam_rot  # (..., 3) in the camera frame; it looks along -z
        depth = -local[..., 2]
        focal_px = self._focal_px()
        col = 0.5 * self.image_size + focal_px * local[..., 0] / depth - 0.5
        row = 0.5 * self.image_size - focal_px * local[..., 1] / depth - 0.5
        return np.stack([row, col], axis=-1)

    def unproject(self, pixel, height: float) -> np.ndarray:
        """The inverse of `project` on a horizontal plane: world (x, y) at z = `height` seen at `pixel`."""
        row, col = pixel
        focal_px, half = self._focal_px(), 0.5 * self.image_size
        local = np.array([(col + 0.5 - half) / focal_px, -(row + 0.5 - half) / focal_px, -1.0])  # camera frame
        cam_pos = self.data.cam_xpos[self.camera_id]
        ray = self.data.cam_xmat[self.camera_id].reshape(3, 3) @ local  # world direction through the pixel
        return (cam_pos + (height - cam_pos[2]) / ray[2] * ray)[:2]

    def _focal_px(self) -> float:
        return 0.5 * self.image_size / np.tan(np.deg2rad(self.model.cam_fovy[self.camera_id]) / 2)

    def close(self) -> None:
        if self.renderer is not None:
            atexit.unregister(self.renderer.close)
            self.renderer.close()
            self.renderer = None
