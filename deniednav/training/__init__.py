"""One training run of any algorithm: typed configs, presets, run directories, the train loop over two backends
(Stable-Baselines3 and sheeprl, :mod:`deniednav.training.backends`), and evaluating a run's policy."""
