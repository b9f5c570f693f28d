"""Mesh pools shipped with `pybullet_data` (file, the file's up axis)."""

from __future__ import annotations

PYBULLET_OBJECTS = (
    ("bunny.obj", "z"), ("duck.obj", "y"), ("teddy2_VHACD_CHs.obj", "y"), ("objects/mug.obj", "z"),
    ("soccerball.obj", "z"), ("sphere_smooth.obj", "z"), ("toys/concave_box.obj", "z"), ("toys/cube.obj", "z"),
    ("toys/cylinder.obj", "z"), ("toys/prism.obj", "z"), ("toys/shape_sorter.obj", "z"),
)
RANDOM_URDFS = tuple((f"random_urdfs/{i:03d}/{i:03d}.obj", "z") for i in range(1000))
POOLS = {"pybullet": PYBULLET_OBJECTS, "random_urdfs": RANDOM_URDFS, "all": PYBULLET_OBJECTS + RANDOM_URDFS}
