"""Planning: the MPC loop, the task it plans for, its checks before the simulator starts, pixel tracking,
ground truth and episode records."""
