"""Stage 1, sampling: the model's function per layer into placed 2D regions (a LayerStack)."""
