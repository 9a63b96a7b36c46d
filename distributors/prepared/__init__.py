"""One instance per call, for a controller: ``Distributor.prepare(r, d, lower, upper)`` and the fast paths behind it."""
