"""Runtime: worker processes (process pool or Ray), thread counts and the allocator setting."""
