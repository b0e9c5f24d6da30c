"""Forward kinematics through SAPIEN's CPU physics system.

SAPIEN cannot load a URDF with ``<visual>`` elements on a machine without a render device (the
loader creates render materials), and collision meshes would only cost cooking time, so both are
stripped from a copy of the URDF before it is loaded: the articulation is used for its kinematics
alone. SAPIEN's poses are float32; they are returned as float64 with the rotation
re-orthonormalised in float64.
"""

from __future__ import annotations

import tempfile
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from datasets.partnet_loader import ArticulatedObject
from geometry.rigid import make_pose, orthonormalise


def kinematic_urdf(urdf_path: Path) -> str:
    """The URDF text with every ``<visual>`` and ``<collision>`` removed."""
    robot = ET.parse(urdf_path).getroot()
    for link in robot.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    return ET.tostring(robot, encoding="unicode")


class SapienKinematics:
    """Per-part link poses of an articulated object for a joint state, computed by SAPIEN.

    Args:
        obj: the object; its ``urdf_path`` is loaded with a fixed root at the identity, and
            poses are in the object's canonical frame: the root link's turned by
            ``obj.canonical_from_root`` (the identity for the procedural families).
    """

    def __init__(self, obj: ArticulatedObject) -> None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "Failed to find system libvulkan": irrelevant here
            import sapien

        self._scene = sapien.Scene([sapien.physx.PhysxCpuSystem()])
        loader = self._scene.create_urdf_loader()
        loader.fix_root_link = True
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "kinematic.urdf"
            path.write_text(kinematic_urdf(obj.urdf_path))
            self._art = loader.load(str(path))
        if self._art is None:
            raise ValueError(f"SAPIEN could not load {obj.urdf_path}")
        links = {link.name: link for link in self._art.get_links()}
        self._part_links = [links[p.root_link] for p in obj.parts]
        active = [j.name for j in self._art.get_active_joints()]
        ours = [j.name for j in obj.joints]
        if sorted(active) != sorted(ours + list(obj.merged_joints)):
            raise ValueError(f"SAPIEN's active joints {active} differ from the URDF's {ours}")
        # SAPIEN's qpos = [our joint states..., merged joints' held values][perm]
        held = list(obj.merged_joints)
        self._perm = np.array(
            [ours.index(n) if n in ours else len(ours) + held.index(n) for n in active],
            dtype=np.int64,
        )
        self._held = np.array([obj.merged_joints[n] for n in held], dtype=np.float64)
        # unturned objects skip the product, which would turn a -0.0 into +0.0 (stores stay
        # byte-identical)
        turned = not np.array_equal(obj.canonical_from_root, np.eye(3))
        self._canonical = make_pose(obj.canonical_from_root) if turned else None

    def link_poses(self, qpos: np.ndarray) -> np.ndarray:
        """Poses of every part's root link for one joint state.

        Args:
            qpos: (J,) float64, joint states in the object's joint order (radians, metres).

        Returns:
            (K, 4, 4) float64 ``object_from_link`` (the object's canonical frame).
        """
        full = np.concatenate([np.asarray(qpos, dtype=np.float64), self._held])
        self._art.set_qpos(full.astype(np.float32)[self._perm])
        m = np.stack([link.entity_pose.to_transformation_matrix() for link in self._part_links])
        out = np.zeros((len(m), 4, 4))
        out[:, :3, :3] = orthonormalise(m[:, :3, :3])  # all links in one call
        out[:, :3, 3] = m[:, :3, 3]
        out[:, 3, 3] = 1.0
        return out if self._canonical is None else self._canonical @ out

    def trajectory_link_poses(self, qpos: np.ndarray) -> np.ndarray:
        """(T, K, 4, 4) float64 ``object_from_link`` for (T, J) joint states."""
        return np.stack([self.link_poses(q) for q in qpos])
