"""The paper end to end: experiment, tables, figures and one report file (``imubench paper``)."""
