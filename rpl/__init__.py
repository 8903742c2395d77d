"""RPL: a plan language for robot tasks, with a projection, reasoning and transformation toolchain."""
