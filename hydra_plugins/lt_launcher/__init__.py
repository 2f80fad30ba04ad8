"""lt's Hydra launcher plugin: Hydra's joblib launcher, the sweep's context pickled once."""
