suite: old
budget: tiny
jobs:
- 2893dc9adc8d86bd
- 748a09c613785f81
definition:
  name: old
  studies:
  - name: one
    train:
    - algos:
      - ppo
      modalities:
      - lidar
      goals: []
      zones:
      - 0.0
      learning_rates: []
      seeds:
      - 0
      steps: 300
      zone_steps: null
      curriculum: 0.0
      curriculum_start: 0.0
      env: {}
      params:
        n_envs: 4
        n_steps: 32
        batch_size: 64
        n_epochs: 2
        net_arch:
        - 16
        - 16
    title: ''
    evaluations: null
    paths: false
  evaluations:
  - name: main
    modalities:
    - lidar
    - camera
    - fusion
    zones:
    - 0.0
    - 3.0
    denied: auto
    map: null
    goal: null
    zone_placement: random
    zone_center:
    - 0.0
    - 0.0
    lidar_effect: null
    lidar_effect_std: null
    camera_effect: null
    goal_effect: null
    seed: 0
    deterministic: true
  description: ''
  budgets:
    tiny:
      preset: smoke
      step_scale: 1.0
      min_steps: 64
      episodes: 4
      repeats: 2
      checkpoints: 1
      evaluations: 0
      eval_episodes: 2
      gpu_jobs: []
      note: ''
      lidar_steps: []
