# The full config of the latest checkpoint (iteration 600, 2400000 frames).
seed: 0
torch_threads: 1
init_from: agents/checkpoints/ppo_grasp.pt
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
    beta: 0.5
curriculum: []
collector:
  kind: lean
  ray_address: ''
  workers: 2
  envs_per_worker: 8
  overlap: false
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
  decoupled: false
  compile: false
logging:
  output_dir: runs/ppo_shipped_regrasp
  checkpoint_every: 5
  tensorboard: false
