"""Distillation: rollouts -> filter -> segment -> smooth/retime -> check -> replay -> library."""
