# The default config on a mixed training distribution: half the worlds hold
# the cube, the rest the primitive stand-ins of the four YCB objects, one each
# in eight (env.props cycles over all workers' worlds). An example of
# training on several objects at once (docs/training.md, "Training on other
# objects, or your own"); benchmarks/mixed_props.py measures its cost.
defaults_from: ppo_grasp.yaml
env:
  props: [cube, cube, cube, cube, cylinder, can, mustard_bottle, wood_block]
logging:
  output_dir: outputs/ppo_grasp_mixed_props
