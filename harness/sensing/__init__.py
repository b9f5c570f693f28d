"""Sensing: what turns a world into per-node measurements. Pose graphs, sensors
(PyBullet and Open3D), the voxel grid and covered-voxel bitsets, and the `Instance`
(one world rendered from every node, cached on disk).

May import: the core (`harness.spec.config`, `harness.files`, `harness.registry`,
`harness.contracts.scene`, `harness.seeding`). Never belief, running or reporting."""
