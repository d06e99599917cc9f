"""inflatables.output."""
