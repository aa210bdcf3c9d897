"""Where things go in the window, as fractions of its size (the study's 1280×720 in the comments)."""

from __future__ import annotations

from dataclasses import dataclass

from coadapt_study.display.errors import DisplayError

#: Share of the window width given to the rendered scene (the rest is the panel).
SCENE_WIDTH_FRACTION = 0.70
#: Smallest window the layout supports, px.
MIN_SIZE = (480, 320)

Rect = tuple[int, int, int, int]  # x, y, width, height in px


@dataclass(frozen=True, slots=True)
class Layout:
    """Rectangles (x, y, w, h in px) of the window's parts and the font sizes (px).

    The scene fills the left 70 %; the panel on the right holds, top to bottom: episode and task, the
    participant's input bar (with ticks) beside its value and the contact indicator, the dominance gauge
    (0 = human, left; 1 = robot, right), the prompt and, during a PPO update, the progress bar.
    """

    size: tuple[int, int]
    scene: Rect
    panel: Rect
    pad: int
    header_y: int
    task_y: int
    input_label_y: int
    input_bar: Rect
    value_x: int
    dominance_label_y: int
    dominance_gauge: Rect
    prompt_y: int
    progress_bar: Rect
    font_episode: int
    font_task: int
    font_label: int
    font_value: int
    font_tick: int
    font_prompt: int

    @classmethod
    def for_size(cls, width: int, height: int) -> Layout:
        """The layout of a ``width`` × ``height`` px window."""
        if width < MIN_SIZE[0] or height < MIN_SIZE[1]:
            raise DisplayError(
                f"window size {width}x{height} px is below the minimum {MIN_SIZE[0]}x{MIN_SIZE[1]}"
            )
        scene_w = round(SCENE_WIDTH_FRACTION * width)
        px, pw = scene_w, width - scene_w
        pad = max(8, round(0.05 * pw))  # 19
        u = height / 720.0  # font unit

        def y(frac: float) -> int:
            return round(frac * height)

        bar = (px + pad + round(0.02 * pw), y(0.22), max(12, round(0.13 * pw)), y(0.38))  # 50 x 274
        inner_w = pw - 2 * pad
        return cls(
            size=(width, height),
            scene=(0, 0, scene_w, height),
            panel=(px, 0, pw, height),
            pad=pad,
            header_y=pad,
            task_y=pad + round(46 * u),
            input_label_y=y(0.165),
            input_bar=bar,
            value_x=px + round(0.50 * pw),
            dominance_label_y=y(0.65),
            dominance_gauge=(px + pad, y(0.715), inner_w, max(8, y(0.04))),
            prompt_y=y(0.805),
            progress_bar=(px + pad, y(0.93), inner_w, max(8, y(0.035))),
            font_episode=max(12, round(46 * u)),
            font_task=max(10, round(28 * u)),
            font_label=max(10, round(27 * u)),
            font_value=max(12, round(58 * u)),
            font_tick=max(9, round(21 * u)),
            font_prompt=max(10, round(33 * u)),
        )
