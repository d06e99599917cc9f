"""inflatables.measured."""
