"""Training: the training loop, its config and resumable state, and the loss."""
