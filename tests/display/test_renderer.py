"""SceneRenderer: the contact marker is clearly visible in contact and absent in the air."""

from __future__ import annotations

import numpy as np
import pytest

from coadapt_study.display.errors import DisplayError
from coadapt_study.display.renderer import SceneRenderer

from .pixels import red_mask

# Half the scene's on-screen size keeps these tests fast; the highlight scales with the image.
W, H = 448, 360


def test_contact_marker_is_clearly_visible_in_contact(contact_scene) -> None:
    with SceneRenderer(contact_scene.plant.model, W, H) as r:
        img = r.render(contact_scene.plant.data)
        assert img.shape == (H, W, 3) and img.dtype == np.uint8
        red = red_mask(img)
        assert red.sum() > 150  # sphere + ring: a few hundred px at 448x360
        assert r.marker_pixel is not None


def test_no_red_pixels_in_the_air(air_scene) -> None:
    with SceneRenderer(air_scene.plant.model, W, H) as r:
        img = r.render(air_scene.plant.data)
        assert red_mask(img).sum() == 0
        assert r.marker_pixel is None


def test_highlight_is_centred_on_the_contact_point(contact_scene) -> None:
    with SceneRenderer(contact_scene.plant.model, W, H) as r:
        img = r.render(contact_scene.plant.data)
        ys, xs = np.nonzero(red_mask(img))
        x, y = r.marker_pixel
        assert abs(xs.mean() - x) < 6 and abs(ys.mean() - y) < 6


def test_highlight_is_drawn_only_into_the_image_not_the_model(contact_scene) -> None:
    model = contact_scene.plant.model
    before = (model.geom_size.copy(), int(model.vis.quality.shadowsize), int(model.vis.quality.offsamples))
    with SceneRenderer(model, W, H, marker_scale=3.0) as r:
        r.render(contact_scene.plant.data)
    np.testing.assert_array_equal(model.geom_size, before[0])
    assert (int(model.vis.quality.shadowsize), int(model.vis.quality.offsamples)) == before[1:]


def test_render_returns_the_reused_buffer(contact_scene) -> None:
    with SceneRenderer(contact_scene.plant.model, W, H) as r:
        assert r.render(contact_scene.plant.data) is r.frame


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"width": 4000, "height": 300}, "offscreen buffer"),
    ({"width": 320, "height": 240, "camera": "no_such_camera"}, "no camera"),
])  # fmt: skip
def test_bad_arguments_raise_display_error(contact_scene, kwargs, match) -> None:
    with pytest.raises(DisplayError, match=match):
        SceneRenderer(contact_scene.plant.model, **kwargs)


def test_render_after_close_raises(contact_scene) -> None:
    r = SceneRenderer(contact_scene.plant.model, 160, 120)
    r.close()
    r.close()
    with pytest.raises(DisplayError, match="closed"):
        r.render(contact_scene.plant.data)
