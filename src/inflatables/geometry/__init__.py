"""inflatables.geometry."""
