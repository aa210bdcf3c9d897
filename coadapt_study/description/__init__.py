"""The robot description both the simulator and the controller's model are built from."""

from coadapt_study.description.panda import PandaDescription, ToolSpec, build_panda_description

__all__ = ["PandaDescription", "ToolSpec", "build_panda_description"]
