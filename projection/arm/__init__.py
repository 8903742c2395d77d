"""The robot's arms: kinematics, the planning scene, grasps, joint paths, executed motions, and
the pick-up and put-down operations built from them.

- `projection.arm.kinematics`: an arm chain's forward and inverse kinematics (`ArmKinematics`).
- `projection.arm.planning_scene`: the robot's kinematic copy of the world as it believes it to be.
- `projection.arm.grasping`: grasp frames and whole pick-up (and place) motions planned on beliefs.
- `projection.arm.joint_paths`: collision-free joint paths, straight or by OMPL's RRT-Connect.
- `projection.arm.motion`: executing arm motions in the world, with collision monitoring.
- `projection.arm.manipulation`: the pick-up and put-down operations.
"""
