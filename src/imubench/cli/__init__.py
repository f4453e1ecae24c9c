"""The ``imubench`` command line: argument parsing only; each subcommand calls the library."""
