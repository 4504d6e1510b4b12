# A probe: the shipped policy (iteration 555 of runs/ppo_worlds16_s4_arm)
# fine-tuned on the arm with p_objVel weighted -30 instead of -10, the
# shipped fine-tune's recipe otherwise (lr 1e-4, the cube). Traced on the
# mustard mesh, the shipped policy drags a held object toward the arm's base
# (runs/ppo_mixed_props/README.md): does a dearer object speed teach it to
# stand still once it holds the object? runs/ppo_objvel30/README.md.
#
# The whole config this run trained with (its checkpoint's), so that
#   python -m agents.train --resume --config runs/ppo_objvel30/config.yaml
# continues it. (ppo_grasp_objvel30.yaml in agents/configs/ before the configs moved here.)
seed: 4
torch_threads: 1
init_from: runs/ppo_worlds16_s4_arm/iteration_00555.pt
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
  total_frames: 800000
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
  output_dir: runs/ppo_objvel30
  checkpoint_every: 5
  snapshot_every: 50
  tensorboard: false
