"""inflatables.experiment."""
