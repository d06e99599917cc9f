"""What was measured: the authors' published files and the agreement of a model with
them (:mod:`.authors`), and k(p) from a user's force-displacement tests
(:mod:`.forcedisp`)."""
