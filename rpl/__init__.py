"""RPL: a plan language for robot tasks, run in a simulation, reasoned about and transformed."""
