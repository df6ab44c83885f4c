"""Simulation: the true plant a controller faces (robot + wearer + unknown dynamics) and trials."""
