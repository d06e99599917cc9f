"""One module per CLI subcommand, each with ``HELP``, ``add_args(parser)`` and ``run(args)``;
``cases`` holds what the subcommands that run many cases share."""
