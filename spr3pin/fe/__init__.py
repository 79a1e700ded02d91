"""The finite-element cross-check on OpenSees (``opensees``): the paper's Table 8 check."""
