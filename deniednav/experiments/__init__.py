"""Training runs: typed configs, presets, run directories, and the train loop."""
