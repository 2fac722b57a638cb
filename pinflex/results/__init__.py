"""What a solve returns: the Pontryagin :class:`Solution` (its measures recomputed from the
problem, its files) and the :class:`DirectSolution`."""
