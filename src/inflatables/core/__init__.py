"""inflatables.core."""
