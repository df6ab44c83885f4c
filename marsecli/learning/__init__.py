"""What the trainers share: the Gaussian-process algebra and the multi-start, elite search."""
