"""Pixel helpers for the display tests."""

from __future__ import annotations

import numpy as np

#: The tests' "reddish" criterion: R > 150, G < 80, B < 80.
RED_MIN_R, RED_MAX_GB = 150, 80


def red_mask(img: np.ndarray) -> np.ndarray:
    """Pixels of an (H, W, 3) image that count as the contact marker's red."""
    return (img[..., 0] > RED_MIN_R) & (img[..., 1] < RED_MAX_GB) & (img[..., 2] < RED_MAX_GB)


def crop(img: np.ndarray, rect: tuple[int, int, int, int]) -> np.ndarray:
    """The (x, y, w, h) part of an (H, W, 3) image."""
    x, y, w, h = rect
    return img[y : y + h, x : x + w]


def color_mask(img: np.ndarray, rgb: tuple[int, int, int]) -> np.ndarray:
    """Pixels exactly of colour ``rgb``."""
    return np.all(img == np.asarray(rgb, dtype=img.dtype), axis=-1)
