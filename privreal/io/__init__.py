"""File formats: atomic writes, the trajectory library (MCAP), franka-csv export."""
