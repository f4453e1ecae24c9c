"""The ``imubench`` command line: one module per subcommand (:mod:`imubench.cli.main` lists them), each parsing its
options and calling the library; nothing is computed here."""
