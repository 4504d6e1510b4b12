# The shipped policy (iteration 200 of runs/ppo_objvel30, p_objVel -30)
# trained on for 2.0 M frames more with the same recipe (arm, the cube,
# lr 1e-4, a new optimiser). That run stopped at 0.8 M frames while its
# evaluations still rose; does the policy go on learning to settle on an
# object it holds (the mustard-bottle mesh), and does Table I hold?
# runs/ppo_objvel30_long/README.md.
#
# The whole config this run trained with (its checkpoint's), so that
#   python -m agents.train --resume --config runs/ppo_objvel30_long/config.yaml
# continues it. (ppo_grasp_objvel30_long.yaml in agents/configs/ before the configs moved here.)
seed: 4
torch_threads: 1
init_from: runs/ppo_objvel30/checkpoint.pt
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
      obj_vel: -30.0
  props: null
curriculum: []
collector:
  kind: lean
  ray_address: ''
  workers: 2
  envs_per_worker: 16
  draw: compiled
  frames_per_batch: 4000
  total_frames: 2000000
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
  output_dir: runs/ppo_objvel30_long
  checkpoint_every: 5
  snapshot_every: 100
  tensorboard: false
