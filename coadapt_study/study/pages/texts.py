"""What the participant reads on the pages between tasks: how to answer, the feedback demonstration,
the start of a task and the break before it (Markdown the page renderer lays out)."""

from __future__ import annotations

from coadapt_study.display.pages import InfoPage

#: The page shown before the first questionnaire: how to answer with each input.
INSTRUCTIONS_MD = """\
## How to answer

You answer every question on this screen. One question is shown at a time.

- **Gamepad:** move with the **d-pad** or the **left stick**, confirm with **✕ (cross)**, go back with
  **○ (circle)**.
- **Keyboard:** move with the **arrow keys**, confirm with **Enter**, go back with **Escape**; type
  free-text answers and correct them with **Backspace**.
- **Mouse:** click an answer, then **Next**; the wheel scrolls long pages.

Before a questionnaire is submitted you see all your answers on one page and can change any of them.
"""


def feedback_demo_md(shown: list[tuple[float, float]], done: bool = False) -> str:
    """The feedback demonstration page: each force error shown so far and the vibration it gives."""
    rows = "\n".join(
        f"- force error **{err:+.0f} N**: vibration **{100 * level:.0f} %**".replace("+0 N", "0 N")
        for err, level in shown
    )
    tail = (
        "That was the whole range. The closer the force is to the target, the stronger the vibration."
        if done
        else "*Feel the gamepad: this is how it vibrates for this force error.*"
    )
    return (
        "The gamepad now vibrates as it will during the tasks, for a series of force errors "
        "(target force minus measured force).\n\n" + rows + "\n\n" + tail
    )


def block_page(task: int, kind: str, max_episodes: int, *, first: bool) -> InfoPage:
    """The page before a task: its start ("press ✕ to start") or, after an earlier task, a break."""
    start = (
        f"Task {task} ({kind}) has up to **{max_episodes} trials**. Before each trial the screen asks you to "
        "press **✕** to start; press **△** during a trial when you think the robot can do the task alone."
    )
    if first:
        return InfoPage(f"start_task{task}", f"Task {task}", start, button=f"Start Task {task}")
    body = (
        "The previous task is finished. Thank you!\n\n"
        "Take a short break: rest your hands and eyes, and tell the experimenter if anything is "
        "uncomfortable.\n\n" + start + "\n\nWhen you are ready, press **✕** to start."
    )
    return InfoPage(f"break_before_task{task}", "Break", body, button=f"Start Task {task}")
