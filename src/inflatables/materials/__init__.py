"""inflatables.materials."""
