"""DreamerV3 through sheeprl: its configuration composed from deniednav's, its environment, its trained policy."""
