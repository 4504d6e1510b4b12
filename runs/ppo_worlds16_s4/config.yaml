# The default recipe (contact first, 16 worlds a worker) with seed 4, the
# long run of the 16-world sweep (docs/training.md, "Sixteen worlds a
# worker"): at 960 k frames it lifted in 100 % of 20 static and 100 % of 20
# dynamic re-grasp trials on the arm (70 / 40 % of 10 on the floating mount).
# runs/ppo_worlds16_s4/README.md lists the stretches of the run.
#
# The whole config this run trained with (its checkpoint's), so that
#   python -m agents.train --resume --config runs/ppo_worlds16_s4/config.yaml
# continues it. (ppo_grasp_worlds16_s4.yaml in agents/configs/ before the configs moved here.)
seed: 4
torch_threads: 1
init_from: null
env:
  task: train
  backend: batched
  physics_threads: null
  task_kwargs:
    mount: floating
    prop: cube
    lift_probability: 1.0
    train_hold_steps: 250
    reward_weights:
      obj_vel: -10.0
curriculum:
- until_frames: 480000
  task_kwargs:
    reward_weights:
      obj_vel: -2.0
collector:
  kind: lean
  ray_address: ''
  workers: 2
  envs_per_worker: 16
  draw: compiled
  frames_per_batch: 4000
  total_frames: 20000000
normalization:
  kind: physical
  init_steps: 4000
network:
  hidden:
  - 64
  - 64
  activation: tanh
  initial_std: 0.6
ppo:
  gamma: 0.99
  lmbda: 0.95
  clip_epsilon: 0.2
  epochs: 10
  minibatch_size: 500
  lr: 0.0003
  entropy_coeff: 0.0
  critic_coeff: 0.5
  max_grad_norm: 0.5
  normalize_advantage: true
  reward_scale: 0.01
  loss: compiled
logging:
  output_dir: runs/ppo_worlds16_s4
  checkpoint_every: 5
  tensorboard: false
