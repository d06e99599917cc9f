"""inflatables.design."""
