"""inflatables.identify."""
