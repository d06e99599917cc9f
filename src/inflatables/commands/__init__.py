"""One module per CLI subcommand, each with ``USAGE``, ``HELP``, ``add_args(parser)`` and
``run(args)`` returning the exit code, one of:"""

#: Success.
EXIT_OK = 0
#: Bad input: a parameter out of range, an unreadable option or data file, an output
#: folder that cannot be written. Nothing is computed and nothing is written.
EXIT_BAD_INPUT = 2
#: No result: a pressure the particle cannot hold, a minimiser that did not converge, a
#: meshing failure. Nothing half-written is left.
EXIT_FAILED = 3
#: A negative answer: the run finished and wrote its outputs, which say that no design
#: meets the targets (``design``: the closest ones are listed, marked as missing them).
EXIT_UNMET = 4
