# PPO on grasp/train, the paper's training distribution, with the recipe of
# docs/training.md: the floating mount, every episode going on into the lift
# and a 5 s hold, p_objVel weighted -2 for the first 480 k frames and -10
# after (contact first). The shipped policy's first link is this config with
# seed 4 (runs/ppo_worlds16_s4/config.yaml); ppo_grasp_paper.yaml is the
# paper's literal set-up. Every field can be overridden from the command
# line, e.g.
#   python -m agents.train collector.total_frames=200000 logging.output_dir=outputs/try
seed: 0
torch_threads: 1            # per process; collector workers use one each
init_from: null             # a checkpoint to fine-tune from (weights and normaliser; new run)

env:
  task: train               # a task of graspsuite.suite.ALL_TASKS
  backend: batched          # batched (graspsuite.batched) | composer: the same transitions bit for bit
  physics_threads: null     # batched: physics threads per process (null: 1 per worker, all cores if single)
  task_kwargs:
    mount: floating         # arm | floating (faster; the policy transfers to the arm)
    prop: cube
    lift_probability: 1.0   # share of episodes that go on into the lift (paper: 0)
    train_hold_steps: 250   # 5 s of hold after the 1 s lift
    reward_weights:
      obj_vel: -10.0        # paper: -2; the other five weights are the paper's
  props: null              # a mixed training distribution: prop names cycled over all workers' worlds
                            # (world j gets props[j % len]), e.g. [cube, cube, cylinder, can];
                            # null: every world has task_kwargs.prop

# Stages of task kwargs by frame count (agents/training/curriculum.py). Contact
# first: p_objVel at the paper's -2 until the hand has learned to touch the
# cube, then -10 (above); with -10 from the start two of four seeds never
# touched it in 960 k frames, with this stage all four lift (docs/log.md,
# "How much the seed matters"). A fine-tune (init_from) sets curriculum=[].
curriculum:
  - until_frames: 480000
    task_kwargs:
      reward_weights:
        obj_vel: -2.0

collector:
  kind: lean                # lean (agents/training/lean_collector.py: multisync's batches bit for bit with draw=torch, faster) | multisync (TorchRL's, the reference) | single (one process: debugging) | ray (a cluster)
  ray_address: ""           # ray only: a cluster address for ray.init; empty: a local Ray instance
  workers: 2                # processes
  envs_per_worker: 16       # environments stepped together in each process (8 before: 16 collects faster and learned as well or better, docs/log.md)
  draw: compiled            # lean only: the workers' action draw: compiled (agents/training/compiled_draw.py, float32 round-off from the actor's) | torch (bit for bit multisync's)
  frames_per_batch: 4000    # 10 grasp episodes of 400 steps
  total_frames: 20000000

normalization:
  kind: physical            # physical (agents/training/observation_scales.py) | random_steps
  init_steps: 4000          # random_steps only: random-action steps for the statistics

network:
  hidden: [64, 64]          # paper: two hidden layers of 64 units
  activation: tanh
  initial_std: 0.6          # of the Gaussian before the tanh squashing

ppo:
  gamma: 0.99
  lmbda: 0.95
  clip_epsilon: 0.2
  epochs: 10
  minibatch_size: 500
  lr: 3.0e-4
  entropy_coeff: 0.0
  critic_coeff: 0.5
  max_grad_norm: 0.5
  normalize_advantage: true
  reward_scale: 0.01        # the critic learns returns x this (O(10) instead of O(1000))
  # compiled (agents/training/compiled_update.py: ClipPPOLoss's losses with the gradients in closed form,
  # all epochs in one numba call; float32 round-off from it) | torchrl (ClipPPOLoss itself, the
  # reference; also the only update with an entropy bonus)
  loss: compiled

logging:
  output_dir: outputs/ppo_grasp
  checkpoint_every: 5
  snapshot_every: 0         # also keep snapshots/iteration_N.pt every N iterations (0: none; not committed)
  tensorboard: true
