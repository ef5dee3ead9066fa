"""One training run of any algorithm: typed configs, presets, run directories, the train loop, its callbacks, and
evaluating a run's policy."""
