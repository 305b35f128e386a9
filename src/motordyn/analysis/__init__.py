"""Analysis: the consistency suite against the reference backends, and the figures."""
