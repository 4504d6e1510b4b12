# The recipe: PPO on grasp/train, the paper's training distribution, from
# scratch to the policy it ships, in stages (agents/training/curriculum.py;
# docs/training.md, "The recipe"). On the floating mount a mix of objects
# (half the worlds hold the cube, one in eight each of the four YCB
# stand-ins) and a yaw stop where the Panda's wrist would stop the hand;
# on the arm three quarters the cube, one in eight each the mustard bottle
# and the wood block; the last stage in a randomised world:
#   contact    0-0.48 M frames   floating mount, the mix, lr 3e-4, p_objVel -2 (the paper's)
#   floating   to 4.8 M          floating mount, the mix, lr 3e-4, p_objVel -10
#   arm        to 7.0 M          the arm, the tall two, lr 1e-4, p_objVel -10
#   final      to 9.4 M          p_objVel -60, every factor of the world drawn each
#                                episode (the fields below, which every stage starts
#                                from); choosing among snapshots
# Every episode goes on into the lift and a 5 s hold. From 7.0 M frames on the
# run evaluates its policy every 100 iterations on selection seeds 500-519
# (the six rows and the four stand-ins, in the paper's world) and keeps the
# best as best.pt (selection.csv beside progress.csv). What each choice
# mended, and on which seeds (docs/training.md, "Across seeds"; docs/log.md):
# the cube alone on the arm lost the tall objects (runs/recipe_cube_s0:
# wood block 4 %, mustard bottle 15 %); with the mix in every stage it lost
# Table I (runs/recipe_mixed_s0); without the stop, or with a stop that only
# held the hand, the arm's wrist limit ended the trials (runs/recipe_floatmix_s0,
# runs/recipe_floatyaw_s0); with the cube alone on the arm the wood block
# stayed at 69-91 % (runs/recipe_cubearm_s0..s3); p_objVel -60 slowed a held bottle
# that the hand pulled out of the workspace (runs/recipe_unrandomised_s0);
# the randomised last stage lifted the YCB mustard mesh (55 -> 96 %,
# runs/recipe_s0). ppo_grasp_unrandomised.yaml is this recipe in the paper's
# world throughout; ppo_grasp_paper.yaml the paper's literal set-up. Every
# field can be overridden from the command line, e.g.
#   python -m agents.train collector.total_frames=200000 logging.output_dir=outputs/try
seed: 0
torch_threads: 1            # per process; collector workers use one each
init_from: null             # a checkpoint to fine-tune from (weights and normaliser; new run)

env:
  task: train               # a task of graspsuite.suite.ALL_TASKS
  backend: batched          # batched (graspsuite.batched) | composer: the same transitions bit for bit
  physics_threads: null     # batched: physics threads per process (null: 1 per worker, all cores if single)
  task_kwargs:
    mount: arm              # arm | floating (faster; the early stages train on it, and the policy transfers)
    prop: cube
    lift_probability: 1.0   # share of episodes that go on into the lift (paper: 0)
    train_push_at_start: 0.0  # share of training pushes at t = 0 (paper: 0; stages set their own)
    beta: 0.8               # share of episodes from the random placement (paper; stages too)
    train_hold_steps: 250   # 5 s of hold after the 1 s lift
    reward_weights:
      obj_vel: -60.0        # paper: -2 (the stages say how it rises); the other five weights are the paper's
    # The last stage's world, drawn each episode (graspsuite/tasks/randomization.py;
    # docs/tasks.md, "Domain randomisation"); the earlier stages set null.
    # The ranges cover the robustness bar of docs/robustness.md and stay
    # inside its sweep's.
    randomization:
      object_mass: [0.5, 2.0]         # x the prop's mass
      object_size: [0.85, 1.15]       # x its lengths, same mass (primitive props)
      friction: [0.4, 2.0]            # x every geom's coefficients
      finger_torque: [0.8, 1.0]       # x the 2 N m finger motors
      push_force: [0.75, 1.5]         # x the scenario's pushes
      key_point_noise: [0.0, 0.06]    # sigma, m (the paper's 0.02)
      visible_key_points: [9, 13]     # of 27 (the paper's 13)
      action_latency: [0, 2]          # control steps of 20 ms
      observation_latency: [0, 2]
  # The training distribution's objects: prop names cycled over all workers'
  # worlds (world j gets props[j % len]); null: every world has task_kwargs.prop.
  # The floating stages set their own mix.
  props: [cube, cube, cube, cube, cube, cube, mustard_bottle, wood_block]

# The stages before the last (which is the config itself). Contact first:
# p_objVel at the paper's -2 until the hand has learned to touch the cube;
# with -10 from the start two of four seeds never touched it in 960 k frames,
# with this stage all four lifted (docs/log.md, "How much the seed matters").
# The object speed then dearer: -30 halved the recovery times and taught the
# hand to settle on a tipped bottle, -60 in the last stage slows a held one
# (docs/log.md). A fine-tune (init_from) sets curriculum=[]. The floating
# stages' yaw stop (+-2.5 rad, the wrist's:
# graspsuite.entities.floating_mount.WRIST_YAW_RANGE) ends an episode as the
# wrist's limit does on the arm.
curriculum:
  # The fields a later stage changes are written out in each earlier stage
  # (randomization, train_push_at_start, beta at the paper's values, a
  # constant step size), so a variant that sets them at the top changes the
  # last stage alone and can branch from a recipe run's arm end
  # (agents/training/branching.py).
  - until_frames: 480000
    name: contact
    task_kwargs: {mount: floating, reward_weights: {obj_vel: -2.0}, floating_yaw_range: [-2.5, 2.5],
                  randomization: null, train_push_at_start: 0.0, beta: 0.8}
    ppo: {lr: 3.0e-4, lr_final: null}
    selection: {every: 0}
    env: {props: [cube, cube, cube, cube, cylinder, can, mustard_bottle, wood_block]}
  - until_frames: 4800000
    name: floating
    task_kwargs: {mount: floating, reward_weights: {obj_vel: -10.0}, floating_yaw_range: [-2.5, 2.5],
                  randomization: null, train_push_at_start: 0.0, beta: 0.8}
    ppo: {lr: 3.0e-4, lr_final: null}
    selection: {every: 0}
    env: {props: [cube, cube, cube, cube, cylinder, can, mustard_bottle, wood_block]}
  - until_frames: 7000000
    name: arm
    task_kwargs: {reward_weights: {obj_vel: -10.0}, randomization: null, train_push_at_start: 0.0,
                  beta: 0.8}
    ppo: {lr_final: null}
    selection: {every: 0}

collector:
  kind: lean                # lean (agents/training/lean_collector.py: multisync's batches bit for bit with draw=torch, faster) | multisync (TorchRL's, the reference) | single (one process: debugging) | ray (a cluster)
  ray_address: ""           # ray only: a cluster address for ray.init; empty: a local Ray instance
  workers: 2                # processes
  envs_per_worker: 16       # environments stepped together in each process (8 before: 16 collects faster and learned as well or better, docs/log.md)
  draw: compiled            # lean only: the workers' action draw: compiled (agents/training/compiled_draw.py, float32 round-off from the actor's) | torch (bit for bit multisync's)
  frames_per_batch: 4000    # 10 grasp episodes of 400 steps
  restart_every: 100        # iterations: a fresh collector (and a checkpoint) every so many, so that a run resumed there repeats the unstopped run bit for bit (0: only at stage starts)
  total_frames: 9400000    # the last stage, final, ends here
  seed: null                # of the collectors' worlds and sampling noise (null: the run's seed); a stage's own draws it anew

normalization:
  kind: physical            # physical (agents/training/observation_scales.py) | random_steps
  init_steps: 4000          # random_steps only: random-action steps for the statistics

network:
  hidden: [64, 64]          # paper: two hidden layers of 64 units
  critic_hidden: null       # the critic's hidden layers (null: hidden's; the actor's stay the paper's)
  activation: tanh
  initial_std: 0.6          # of the Gaussian before the tanh squashing

ppo:
  gamma: 0.99
  lmbda: 0.95
  clip_epsilon: 0.2
  epochs: 10
  minibatch_size: 500
  lr: 1.0e-4                # the arm's; the floating stages' 3e-4
  lr_final: null            # a stage's step size at its end, reached linearly from lr over its frames (null: lr throughout)
  entropy_coeff: 0.0
  critic_coeff: 0.5
  max_grad_norm: 0.5
  normalize_advantage: true
  reward_scale: 0.01        # the critic learns returns x this (O(10) instead of O(1000))
  # compiled (agents/training/compiled_update.py: ClipPPOLoss's losses with the gradients in closed form,
  # all epochs in one numba call; float32 round-off from it) | torchrl (ClipPPOLoss itself, the
  # reference; also the only update with an entropy bonus)
  loss: compiled

# Choosing the best snapshot inside the run (agents/training/selection.py):
# every `every` iterations (0: never; a stage may set it) the policy is
# evaluated on `trials` trials a row from seed `seed` (all below 1000, the
# reporting seeds), best.pt keeps the best by `criterion` and selection.csv
# records every evaluation.
selection:
  every: 100                # the stages that do not choose set 0
  rows: [static, dynamic_5n, dynamic_8n, close_finger_regrasp, shallow_regrasp, dynamic_regrasp]
  trials: 20
  seed: 500                 # selection seeds 500-519
  props: true               # also the four stand-ins (static)
  test: lift                # each trial's test: lift (half the time of lift_and_shake) | lift_and_shake
  criterion: mean_lift      # the mean lift over rows (and props); ties: the shorter mean recovery | bar: the least shortfall below the bar (rows at the paper's lift less 5 points, props at 85 %), then mean_lift's
  workers: 2

logging:
  output_dir: outputs/ppo_grasp
  checkpoint_every: 5
  snapshot_every: 0         # also keep snapshots/iteration_N.pt every N iterations (0: none; not committed)
  tensorboard: true
  part_seconds: false       # also part_seconds.csv: each worker's batch seconds by part (benchmarks)
