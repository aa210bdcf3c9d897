"""Locate example-robot-data's Panda URDF and prepare the one text MuJoCo and Pinocchio both read.

The URDF is never copied into the repository: it is read from the installed ``example-robot-data``
distribution. The prepared text differs from the original in four documented ways, applied before
either library sees it so that their dynamics stay equal:

1. the hand, its TCP frame and the two fingers are removed (the fingers are removed, not fixed);
2. a rigid tool link (mass, centre of mass and inertia from the protocol) is fixed to the flange
   ``panda_link8``, and a massless ``tool_tip`` link is fixed at the centre of its spherical tip;
3. ``<visual>`` elements are dropped (MuJoCo cannot read the ``.dae`` meshes; the STL collision
   meshes are shown instead) and ``package://`` mesh paths are made absolute;
4. joint ``<dynamics>`` (damping 0.003, friction) are dropped: neither model carries joint friction.
"""

from __future__ import annotations

import importlib.metadata
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from coadapt_study.errors import DescriptionError

DISTRIBUTION = "example-robot-data"
_PREFIX = "cmeel.prefix/share/example-robot-data"
PANDA_URDF = "robots/panda_description/urdf/panda.urdf"

#: Names of the arm joints, base to flange.
ARM_JOINTS: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, 8))
FLANGE_LINK = "panda_link8"
TOOL_LINK = "tool"
TIP_LINK = "tool_tip"
ELBOW_LINK = "panda_link4"
_REMOVED_LINKS = ("panda_hand", "panda_hand_tcp", "panda_leftfinger", "panda_rightfinger")


@dataclass(frozen=True, slots=True)
class ToolSpec:
    """A cylindrical shaft with a spherical tip, mounted coaxially on the flange (along flange +z).

    Lengths in m, mass in kg. The shaft's inertia is that of a solid cylinder of ``shaft_radius_m``
    and ``length_m``; the tip centre sits ``length_m`` below the flange.
    """

    mass_kg: float
    length_m: float
    shaft_radius_m: float
    tip_radius_m: float

    def inertia(self) -> tuple[float, float, float]:
        """Principal moments (ixx, iyy, izz) about the centre of mass, kg m^2."""
        m, r, h = self.mass_kg, self.shaft_radius_m, self.length_m
        ixx = m * (3 * r * r + h * h) / 12.0
        return ixx, ixx, 0.5 * m * r * r


@dataclass(frozen=True, slots=True)
class PandaDescription:
    """The prepared URDF text and the names the two models share."""

    urdf_text: str
    source_path: Path
    mesh_dir: Path
    tool: ToolSpec
    arm_joints: tuple[str, ...] = ARM_JOINTS
    flange_link: str = FLANGE_LINK
    tool_link: str = TOOL_LINK
    tip_link: str = TIP_LINK
    elbow_link: str = ELBOW_LINK


def find_panda_urdf() -> Path:
    """Path of the Panda URDF inside the installed example-robot-data distribution."""
    try:
        dist = importlib.metadata.distribution(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        raise DescriptionError(
            f"the '{DISTRIBUTION}' package is not installed (pip install {DISTRIBUTION})"
        ) from None
    path = Path(str(dist.locate_file(f"{_PREFIX}/{PANDA_URDF}")))
    if not path.is_file():
        raise DescriptionError(f"{DISTRIBUTION} is installed but has no Panda URDF at {path}")
    return path


def _fmt(v: float) -> str:
    return repr(float(v))


def _tool_xml(tool: ToolSpec) -> str:
    ixx, iyy, izz = tool.inertia()
    com_z = tool.length_m / 2.0
    return f"""
  <link name="{TOOL_LINK}">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 {_fmt(com_z)}"/>
      <mass value="{_fmt(tool.mass_kg)}"/>
      <inertia ixx="{_fmt(ixx)}" ixy="0" ixz="0" iyy="{_fmt(iyy)}" iyz="0" izz="{_fmt(izz)}"/>
    </inertial>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="{FLANGE_LINK}"/>
    <child link="{TOOL_LINK}"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
  </joint>
  <link name="{TIP_LINK}"/>
  <joint name="tool_tip_joint" type="fixed">
    <parent link="{TOOL_LINK}"/>
    <child link="{TIP_LINK}"/>
    <origin rpy="0 0 0" xyz="0 0 {_fmt(tool.length_m)}"/>
  </joint>
"""


def prepare_urdf_text(original: str, mesh_root: Path, tool: ToolSpec) -> str:
    """Apply the four documented changes to the original URDF text (see the module docstring)."""
    try:
        root = ET.fromstring(original)
    except ET.ParseError as exc:
        raise DescriptionError(f"Panda URDF does not parse: {exc}") from None
    removed = set(_REMOVED_LINKS)
    for link in list(root.findall("link")):
        if link.get("name") in removed:
            root.remove(link)
    for joint in list(root.findall("joint")):
        child = joint.find("child")
        if child is not None and child.get("link") in removed:
            root.remove(joint)
            continue
        dyn = joint.find("dynamics")
        if dyn is not None:
            joint.remove(dyn)
        sc = joint.find("safety_controller")
        if sc is not None:
            joint.remove(sc)
    for link in root.findall("link"):
        for vis in list(link.findall("visual")):
            link.remove(vis)
    text = ET.tostring(root, encoding="unicode")
    text = re.sub(r"package://example-robot-data/", str(mesh_root).rstrip("/") + "/", text)
    text = text.replace("</robot>", _tool_xml(tool) + "</robot>")
    return '<?xml version="1.0" ?>\n' + text


@lru_cache(maxsize=8)
def build_panda_description(tool: ToolSpec) -> PandaDescription:
    """Read the installed Panda URDF and return the prepared description (cached per tool)."""
    path = find_panda_urdf()
    # path = <prefix>/robots/panda_description/urdf/panda.urdf ; package root = <prefix>
    package_root = path.parents[3]
    text = prepare_urdf_text(path.read_text(encoding="utf-8"), package_root, tool)
    return PandaDescription(
        urdf_text=text,
        source_path=path,
        mesh_dir=package_root / "robots/panda_description/meshes/collision",
        tool=tool,
    )
