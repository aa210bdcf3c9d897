"""The participant's live display (paper section II.D, Channel-2: visual feedback).

- :class:`SceneRenderer` (:mod:`.renderer`): MuJoCo offscreen rendering with a visible contact marker.
- :class:`DisplayState` (:mod:`.state`): the panel's content per frame.
- :class:`StudyDisplay` (:mod:`.window`): the pygame window (or headless surface), ``draw`` / ``pump``.
- :func:`render_demo_screenshot` (:mod:`.demo`): one frame of a demo scene as PNG.

Import :mod:`.demo` only when needed: it builds the controller (Pinocchio).
"""

from pathlib import Path

from coadapt_study.display.errors import DisplayError
from coadapt_study.display.fps import FpsMeter
from coadapt_study.display.renderer import SceneRenderer
from coadapt_study.display.state import (
    PROMPT_LEARNING,
    PROMPT_PAUSED,
    PROMPT_RUNNING,
    PROMPT_START,
    DisplayState,
)
from coadapt_study.display.window import FrameTiming, StudyDisplay

__all__ = [
    "PROMPT_LEARNING",
    "PROMPT_PAUSED",
    "PROMPT_RUNNING",
    "PROMPT_START",
    "DisplayError",
    "DisplayState",
    "FpsMeter",
    "FrameTiming",
    "SceneRenderer",
    "StudyDisplay",
    "render_demo_screenshot",
]


def render_demo_screenshot(
    path: str | Path, in_contact: bool = True, width: int = 1280, height: int = 720
) -> Path:
    """One headless frame of the demo scene as PNG at ``path`` (in contact: the red marker shown).

    See :func:`coadapt_study.display.demo.render_demo_screenshot`.
    """
    # imports the controller and Pinocchio: the window and the pad check page do without them
    from coadapt_study.display.demo import render_demo_screenshot as _render

    return _render(path, in_contact, width, height)
