# The arm fine-tune of the seed-4 16-world run, as the shipped recipe
# fine-tunes its floating run: a new run from the weights and normaliser of
# runs/ppo_worlds16_s4/checkpoint.pt on the arm mount, at a lower step size,
# p_objVel -10 throughout. runs/ppo_worlds16_s4_arm/README.md lists its
# stretches and evaluations.
#
# The whole config this run trained with (its checkpoint's), so that
#   python -m agents.train --resume --config runs/ppo_worlds16_s4_arm/config.yaml
# continues it. (ppo_grasp_worlds16_s4_arm.yaml in agents/configs/ before the configs moved here.)
seed: 4
torch_threads: 1
init_from: runs/ppo_worlds16_s4/checkpoint.pt
env:
  task: train
  backend: batched
  physics_threads: null
  task_kwargs:
    mount: arm
    prop: cube
    lift_probability: 1.0
    train_hold_steps: 250
    reward_weights:
      obj_vel: -10.0
curriculum: []
collector:
  kind: lean
  ray_address: ''
  workers: 2
  envs_per_worker: 16
  draw: compiled
  frames_per_batch: 4000
  total_frames: 2400000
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
  lr: 0.0001
  entropy_coeff: 0.0
  critic_coeff: 0.5
  max_grad_norm: 0.5
  normalize_advantage: true
  reward_scale: 0.01
  loss: compiled
logging:
  output_dir: runs/ppo_worlds16_s4_arm
  checkpoint_every: 5
  tensorboard: false
