"""Simulation: the MuJoCo scene and batched stepping."""
