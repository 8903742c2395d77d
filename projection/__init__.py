"""The pybullet projection (not built yet): world, robot, process modules, noise models."""
