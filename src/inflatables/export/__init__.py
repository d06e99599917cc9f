"""inflatables.export."""
