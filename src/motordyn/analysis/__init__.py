"""Analysis: the consistency suite against the reference backends, the cross-check and the whole-body terms
(the article's figures are in the application layer, :mod:`motordyn.app.plots`)."""
