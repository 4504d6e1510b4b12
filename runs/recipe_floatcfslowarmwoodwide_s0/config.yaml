seed: 0
torch_threads: 1
init_from: null
env:
  task: train
  backend: batched
  physics_threads: null
  task_kwargs:
    mount: arm
    prop: cube
    lift_probability: 1.0
    train_push_at_start: 0.0
    beta: 0.8
    train_hold_steps: 250
    reward_weights:
      obj_vel: -60.0
    randomization:
      object_mass:
      - 0.5
      - 2.0
      object_size:
      - 0.85
      - 1.15
      friction:
      - 0.4
      - 2.0
      finger_torque:
      - 0.8
      - 1.0
      push_force:
      - 0.75
      - 1.5
      key_point_noise:
      - 0.0
      - 0.06
      visible_key_points:
      - 9
      - 13
      action_latency:
      - 0
      - 2
      observation_latency:
      - 0
      - 2
    object_workspace:
    - - 0.5
      - 0.8
    - - -0.35
      - 0.35
  props:
  - cube
  - cube
  - cube
  - cube
  - cube
  - mustard_bottle
  - wood_block
  - wood_block
curriculum:
- until_frames: 480000
  name: contact
  task_kwargs:
    mount: floating
    reward_weights:
      obj_vel: -2.0
    floating_yaw_range:
    - -2.5
    - 2.5
    randomization: null
    train_push_at_start: 0.0
    beta: 0.8
    object_workspace: null
  ppo:
    lr: 0.0003
    lr_final: null
  selection:
    every: 0
  env:
    props:
    - cube
    - cube
    - cube
    - cube
    - cylinder
    - can
    - mustard_bottle
    - wood_block
- until_frames: 4800000
  name: floating
  task_kwargs:
    mount: floating
    reward_weights:
      obj_vel: -10.0
    floating_yaw_range:
    - -2.5
    - 2.5
    randomization: null
    train_push_at_start: 0.0
    beta: 0.75
    close_finger_share: 0.8
    object_workspace: null
  ppo:
    lr: 0.0003
    lr_final: null
  selection:
    every: 0
  env:
    props:
    - cube
    - cube
    - cube
    - cube
    - cylinder
    - can
    - mustard_bottle
    - wood_block
- until_frames: 7000000
  name: arm
  task_kwargs:
    reward_weights:
      obj_vel: -10.0
    randomization: null
    train_push_at_start: 0.0
    beta: 0.8
  ppo:
    lr_final: null
    lr: 5.0e-05
  selection:
    every: 0
collector:
  kind: lean
  ray_address: ''
  workers: 2
  envs_per_worker: 16
  draw: compiled
  frames_per_batch: 4000
  restart_every: 100
  total_frames: 9400000
  seed: null
normalization:
  kind: physical
  init_steps: 4000
network:
  hidden:
  - 64
  - 64
  critic_hidden: null
  activation: tanh
  initial_std: 0.6
ppo:
  gamma: 0.99
  lmbda: 0.95
  clip_epsilon: 0.2
  epochs: 10
  minibatch_size: 500
  lr: 0.0001
  lr_final: null
  entropy_coeff: 0.0
  critic_coeff: 0.5
  max_grad_norm: 0.5
  normalize_advantage: true
  reward_scale: 0.01
  loss: compiled
selection:
  every: 100
  rows:
  - static
  - dynamic_5n
  - dynamic_8n
  - close_finger_regrasp
  - shallow_regrasp
  - dynamic_regrasp
  trials: 20
  seed: 500
  props: true
  test: lift
  criterion: mean_lift
  workers: 2
logging:
  output_dir: runs/recipe_floatcfslowarmwoodwide_s0
  checkpoint_every: 5
  snapshot_every: 0
  tensorboard: false
  part_seconds: false
