"""Offscreen rendering of the study scene with a clearly visible contact marker.

The contact marker of :mod:`coadapt_study.sim.scene` is a 12 mm sphere centred on the contact point: half
of it is inside the table and most of the rest is hidden by the tool tip, so on screen it is a few pixels.
The renderer makes it visible in two ways, both on the rendered image only (the model and the simulation
are not changed):

1. **Bigger sphere.** After ``update_scene`` the marker's entry in the visual scene is scaled by
   ``marker_scale`` (default 2.5: a 30 mm red dome around the tip) and placed at the marker's mocap
   position (the plant moves the mocap body in ``update_marker()`` after the step, so ``geom_xpos`` may be
   one step old or still at the hidden position).
2. **Screen-space ring.** While the marker is shown (alpha > 0) a red ring is drawn around its projected
   position, with a radius of ``ring_radius_m`` at the marker's depth, at least ``1/30`` of the image
   height, so it stays visible at any render size.

Rendering speed: on a machine without a GPU (Mesa llvmpipe through EGL) the default 4096² shadow map and
4× multisampling cost ~45 ms per frame; this renderer creates its context with ``shadow_size=1024`` and
``multisamples=0`` (~16 ms at 896×720), set through ``model.vis.quality`` only while the context is made
and restored right after.
"""

from __future__ import annotations

import math
from functools import lru_cache

import mujoco
import numpy as np

from coadapt_study.display.errors import DisplayError
from coadapt_study.sim.scene import CAMERA, MARKER_GEOM

#: Colour (RGB, 0-255) of the highlight ring; reddish by the tests' criterion (R > 150, G < 80, B < 80).
RING_RGB = (235, 20, 20)


@lru_cache(maxsize=32)
def _ring_mask(radius_px: int, thickness_px: int) -> np.ndarray:
    """Boolean (2R+1, 2R+1) mask of a ring of outer radius R = ``radius_px``."""
    r = np.arange(-radius_px, radius_px + 1)
    d2 = r[:, None] ** 2 + r[None, :] ** 2
    inner = max(radius_px - thickness_px, 0)
    return (d2 <= radius_px**2) & (d2 > inner**2)


class SceneRenderer:
    """Renders ``data`` from a fixed camera into a reused (H, W, 3) uint8 buffer.

    Args:
        model: the compiled study scene (e.g. ``MujocoPlant.model``).
        width, height: image size in px; at most the model's offscreen buffer (1280×960 for the study scene).
        camera: camera name.
        marker_scale: visual scale of the contact marker sphere (1 = its physical size).
        ring_radius_m: radius of the highlight ring around the contact point, m at the marker's depth;
            0 disables the ring.
        shadow_size: shadow-map size in px (0 = no shadows).
        multisamples: MSAA samples of the offscreen buffer.

    Raises:
        DisplayError: the size exceeds the offscreen buffer, the camera does not exist, or no OpenGL context
            can be made (headless machines need ``MUJOCO_GL=egl`` or ``osmesa``).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        width: int,
        height: int,
        camera: str = CAMERA,
        *,
        marker_scale: float = 2.5,
        ring_radius_m: float = 0.045,
        shadow_size: int = 1024,
        multisamples: int = 0,
    ) -> None:
        off_w, off_h = int(model.vis.global_.offwidth), int(model.vis.global_.offheight)
        if not (0 < width <= off_w and 0 < height <= off_h):
            raise DisplayError(
                f"render size {width}x{height} px must be within the model's offscreen buffer {off_w}x{off_h}"
            )
        self._camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if self._camera_id < 0:
            raise DisplayError(f"the model has no camera named {camera!r}")
        if marker_scale <= 0.0 or ring_radius_m < 0.0:
            raise DisplayError(
                f"marker_scale must be > 0 and ring_radius_m >= 0 m, got {marker_scale}, {ring_radius_m}"
            )
        self.model = model
        self.width = int(width)
        self.height = int(height)
        self.camera = camera
        self.marker_scale = float(marker_scale)
        self.ring_radius_m = float(ring_radius_m)
        self._marker_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, MARKER_GEOM)
        self._marker_mocap = -1
        if self._marker_geom >= 0:
            self._marker_mocap = int(model.body_mocapid[model.geom_bodyid[self._marker_geom]])
        self._renderer = self._make_renderer(shadow_size, multisamples)
        self._buf = np.zeros((self.height, self.width, 3), dtype=np.uint8)
        self._marker_world = np.zeros(3)
        #: Pixel (x, y) of the contact marker in the last frame, None when it was hidden or off-screen.
        self.marker_pixel: tuple[int, int] | None = None

    def _make_renderer(self, shadow_size: int, multisamples: int) -> mujoco.Renderer:
        quality = self.model.vis.quality
        saved = (int(quality.shadowsize), int(quality.offsamples))
        quality.shadowsize = int(shadow_size)
        quality.offsamples = int(multisamples)
        try:
            return mujoco.Renderer(self.model, self.height, self.width)
        except Exception as exc:  # mujoco raises plain RuntimeError / FatalError for GL problems
            raise DisplayError(
                f"cannot create a MuJoCo OpenGL context ({exc}); without a screen set MUJOCO_GL=egl"
            ) from exc
        finally:
            quality.shadowsize, quality.offsamples = saved

    @property
    def frame(self) -> np.ndarray:
        """The image buffer (H, W, 3) uint8 that :meth:`render` fills (reused by every call)."""
        return self._buf

    def marker_visible(self) -> bool:
        """True when the plant shows the contact marker (its alpha is > 0)."""
        return self._marker_geom >= 0 and float(self.model.geom_rgba[self._marker_geom, 3]) > 0.0

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """Render ``data`` and return the image, (H, W, 3) uint8, top row first.

        The returned array is the renderer's own buffer, overwritten by the next call: copy it to keep it.
        """
        r = self._renderer
        if r is None:
            raise DisplayError("render() on a closed SceneRenderer")
        r.update_scene(data, camera=self._camera_id)
        visible = self.marker_visible()
        if visible:
            self._place_marker(data, r.scene)
        r.render(out=self._buf)
        self.marker_pixel = None
        if visible and self.ring_radius_m > 0.0:
            self._draw_ring(r.scene)
        return self._buf

    def _place_marker(self, data: mujoco.MjData, scene: mujoco.MjvScene) -> None:
        """Move the marker's scene geom to the mocap position and scale it."""
        gid = self._marker_geom
        if self._marker_mocap >= 0:
            self._marker_world[:] = data.mocap_pos[self._marker_mocap]
        else:
            self._marker_world[:] = data.geom_xpos[gid]
        radius = float(self.model.geom_size[gid, 0]) * self.marker_scale
        for i in range(scene.ngeom):
            g = scene.geoms[i]
            if g.objtype == mujoco.mjtObj.mjOBJ_GEOM and g.objid == gid:
                g.pos[:] = self._marker_world
                g.size[:] = radius
                break

    def _draw_ring(self, scene: mujoco.MjvScene) -> None:
        """Draw the highlight ring around the marker's projected position into the buffer."""
        # the scene holds two eye cameras offset by the inter-pupillary distance; a mono render uses
        # their average (as mjr_render does)
        cam, cam_r = scene.camera[0], scene.camera[1]
        pos = 0.5 * (np.asarray(cam.pos) + np.asarray(cam_r.pos))
        forward = np.asarray(cam.forward)
        up = np.asarray(cam.up)
        right = np.cross(forward, up)
        rel = self._marker_world - pos
        depth = float(rel @ forward)
        if depth <= float(cam.frustum_near):
            return
        h, w = self.height, self.width
        # px per unit of tan(angle): the vertical frustum spans the image height
        focal = h * float(cam.frustum_near) / float(cam.frustum_top - cam.frustum_bottom)
        cx = 0.5 * w + focal * float(rel @ right) / depth
        cy = 0.5 * h - focal * float(rel @ up) / depth
        if not (math.isfinite(cx) and math.isfinite(cy)):
            return
        x, y = round(cx), round(cy)
        thickness = max(2, round(h / 200))
        radius = max(round(h / 30), round(focal * self.ring_radius_m / depth)) + thickness
        mask = _ring_mask(radius, thickness)
        x0, y0, x1, y1 = x - radius, y - radius, x + radius + 1, y + radius + 1
        cx0, cy0, cx1, cy1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
        if cx0 >= cx1 or cy0 >= cy1:
            return
        sub = mask[cy0 - y0 : cy1 - y0, cx0 - x0 : cx1 - x0]
        self._buf[cy0:cy1, cx0:cx1][sub] = RING_RGB
        if 0 <= x < w and 0 <= y < h:
            self.marker_pixel = (x, y)

    def close(self) -> None:
        """Free the OpenGL context. Safe to call twice."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None  # type: ignore[assignment]

    def __enter__(self) -> SceneRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
