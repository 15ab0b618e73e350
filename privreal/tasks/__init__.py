"""Tasks: push-grasp and pivot-grasp (a variant with walls), their config and terms."""
