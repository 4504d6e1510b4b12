# The shipped policy (iteration 555 of runs/ppo_worlds16_s4_arm) fine-tuned
# on the arm on a mixed training distribution: half the worlds hold the
# cube, the rest the primitive stand-ins of the four YCB objects, one each
# in eight (env.props cycles over all 32 worlds). The shipped recipe's
# fine-tune otherwise (lr 1e-4, p_objVel -10). Trained on the cube alone the
# policy lifts the round and tall objects less often than the policy shipped
# before it; a probe on the cylinder alone (runs/ppo_shipped_cylinder)
# lifted all four more often on 30 seeds. The YCB meshes stay unseen.
# runs/ppo_mixed_props/README.md lists its stretches and evaluations.
defaults_from: ppo_grasp_worlds16_s4_arm.yaml
init_from: runs/ppo_worlds16_s4_arm/iteration_00555.pt
env:
  props: [cube, cube, cube, cube, cylinder, can, mustard_bottle, wood_block]
collector:
  total_frames: 2000000
logging:
  output_dir: runs/ppo_mixed_props
  snapshot_every: 50
