"""What the scores are made of: the paper's and BROAD's error measures (:mod:`~imubench.measures.metrics`), the
errors over time and relative errors (:mod:`~imubench.measures.over_time`), and how often their intervals hold a known
answer (:mod:`~imubench.measures.known_answers`). Pure numpy."""
