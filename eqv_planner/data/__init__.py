"""Learning-from-interaction data: collection (offline random, online adaptive), storage, loading."""
