"""The closed control loop: MuJoCo plant + Pinocchio impedance controller + task reference at 1 kHz."""

from coadapt_study.loop.control_loop import ControlLoop, LoopStats

__all__ = ["ControlLoop", "LoopStats"]
