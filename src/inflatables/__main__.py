"""``python -m inflatables``: the command line (:func:`inflatables.cli.main`)."""

from .cli import main

raise SystemExit(main())
